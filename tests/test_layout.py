"""`iksolve.kernels.layout`: every field of every layout packs and unpacks to itself."""

import numpy as np
import pytest
from numba import njit

import iksolve as ik
from iksolve.figures import arm7
from iksolve.kernels import layout
from iksolve.solvers.jacobian import make_plan
from iksolve.solvers.options import Options


def _distinct(fields, start=1.0):
    """A value per field, all entries different, so a shifted column cannot go unseen."""
    values, at = {}, start
    for name, width in fields:
        values[name] = at if width == 1 else np.arange(at, at + width)
        at += width
    return values


@pytest.mark.parametrize("fields", [layout.GOAL_FIELDS, layout.FLOAT_PARAMS, layout.INT_PARAMS,
                                    layout.INFO_FIELDS])
def test_pack_and_unpack_round_trip_every_field(fields):
    values = _distinct(fields)
    row = layout.pack(fields, values)
    assert row.shape == (sum(width for _, width in fields),)
    back = layout.unpack(fields, row)
    assert list(back) == [name for name, _ in fields]
    for name, value in values.items():
        assert np.array_equal(back[name], value)


def test_pack_names_a_missing_or_unknown_field():
    with pytest.raises(KeyError, match="target"):  # the first field without a value
        layout.pack(layout.GOAL_FIELDS, {"point": (0, 0, 0)})
    with pytest.raises(KeyError, match="wieght"):
        layout.pack(layout.GOAL_FIELDS, {"wieght": 1.0}, layout.GOAL_DEFAULTS)


def test_the_named_columns_are_the_field_starts():
    starts = np.cumsum([0] + [width for _, width in layout.GOAL_FIELDS])
    names = [name for name, _ in layout.GOAL_FIELDS]
    columns = (layout.G_POINT, layout.G_TARGET, layout.G_ROTATION, layout.G_AXIS,
               layout.G_WEIGHT, layout.G_DISTANCE, layout.G_TOLERANCE)
    assert list(columns) == [int(starts[names.index(n)]) for n in names]
    assert layout.GOAL_FLOATS == starts[-1]
    assert layout.KIND_ROWS.tolist() == [3, 3, 6, 3, 1]
    assert layout.STATUSES[layout.TIME_LIMIT] == "time_limit"


def _goals():
    target = np.eye(4)
    target[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    target[:3, 3] = (0.3, 0.2, 0.5)
    return {
        "position": (ik.Position("flange", (0.1, 0.2, 0.3), weight=2.0, point=(0, 0, 0.1)),
                     {"point": (0, 0, 0.1), "target": (0.1, 0.2, 0.3), "weight": 2.0}),
        "orientation": (ik.Orientation("flange", target[:3, :3], weight=0.5),
                        {"rotation": target[:3, :3], "weight": 0.5}),
        "pose": (ik.Pose("flange", target, weight=3.0, point=(0.01, 0, 0)),
                 {"point": (0.01, 0, 0), "target": target[:3, 3], "rotation": target[:3, :3],
                  "weight": 3.0}),
        "aim": (ik.Aim("flange", axis=(0, 0, 2), point=(1.0, 2.0, 3.0)),
                {"target": (1.0, 2.0, 3.0), "axis": (0, 0, 1)}),
        "distance": (ik.Distance("flange", 0.25, other="link3", point=(0, 0, 0.1),
                                 other_point=(0.2, 0, 0)),
                     {"point": (0, 0, 0.1), "target": (0.2, 0, 0), "distance": 0.25}),
    }


@pytest.mark.parametrize("kind", layout.GOAL_KINDS)
def test_every_goal_writes_its_row_by_the_field_list(kind):
    goal, fields = _goals()[kind]
    model = arm7()
    ints, row = goal.kernel_arrays(model)
    assert ints[0, layout.G_KIND] == layout.GOAL_KINDS.index(kind) == goal.kind
    assert ints[0, layout.G_FRAME] == model.frame_index("flange")
    expected = layout.pack(layout.GOAL_FIELDS, fields, layout.GOAL_DEFAULTS)
    np.testing.assert_allclose(row[0], expected, atol=1e-15)
    assert ik.goals.row_count(ints) == layout.KIND_ROWS[goal.kind]


@njit
def _unpacked_copies(plan_int, plan_flt):
    (joint_int, prim_int, col_int, scalar_q, scalar_v, quat_q, quat_v, iparams, shape_int,
     pairs, origin, prim_flt, col_mult, lower, upper, sample_lo, sample_hi, rest, scale,
     step_limit, fparams, shape_flt) = layout.unpack_plan(plan_int, plan_flt)
    return (joint_int.copy(), prim_int.copy(), col_int.copy(), scalar_q.copy(),
            scalar_v.copy(), quat_q.copy(), quat_v.copy(), iparams.copy(), shape_int.copy(),
            pairs.copy(), origin.copy(), prim_flt.copy(), col_mult.copy(), lower.copy(),
            upper.copy(), sample_lo.copy(), sample_hi.copy(), rest.copy(), scale.copy(),
            step_limit.copy(), fparams.copy(), shape_flt.copy())


def test_the_packed_plan_unpacks_in_compiled_code_to_every_field():
    rng = np.random.default_rng(0)
    shapes = {"joint_int": (4, 5), "prim_int": (6, 5), "col_int": (3, 2), "scalar_q": (5,),
              "scalar_v": (5,), "quat_q": (2,), "quat_v": (2,), "iparams": (7,),
              "origin": (4, 4, 4), "prim_flt": (6, 5), "col_mult": (3,), "lower": (13,),
              "upper": (13,), "sample_lo": (13,), "sample_hi": (13,), "rest": (13,),
              "scale": (11,), "step_limit": (11,), "fparams": (12,), "shape_int": (3, 2),
              "pairs": (4, 2), "shape_flt": (3, layout.SHAPE_FLOATS + 1)}
    arrays = {name: (rng.integers(0, 1000, shape) if name in dict(layout.PLAN_INTS)
                     else rng.normal(size=shape)) for name, shape in shapes.items()}
    plan_int, plan_flt = layout.pack_plan(arrays)
    order = [name for name, _ in layout.PLAN_INTS] + [name for name, _ in layout.PLAN_FLOATS]
    for name, got in zip(order, _unpacked_copies(plan_int, plan_flt), strict=True):
        assert got.shape == shapes[name], name
        assert np.array_equal(got, arrays[name]), name


def test_a_real_plan_carries_the_options_by_name():
    model = arm7()
    options = Options.from_kwargs({"tolerance": 2e-5, "max_iterations": 17, "seed": 4}, "lm")
    plan = make_plan(model, "lm", options, 1.0 / model.stiffness)
    fparams, iparams = plan.params
    floats = layout.unpack(layout.FLOAT_PARAMS, fparams)
    ints = layout.unpack(layout.INT_PARAMS, iparams)
    assert floats["tolerance"] == 2e-5 and floats["time_limit"] == np.inf
    assert ints["method"] == layout.LM and ints["max_iterations"] == 17 and ints["seed"] == 4
    copies = _unpacked_copies(*plan.packed[:2])
    assert np.array_equal(copies[0], model._joint_int)
    assert np.array_equal(copies[7], iparams) and np.array_equal(copies[-2], fparams)
