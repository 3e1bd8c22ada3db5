"""Design sweeps on the bundled NVF car: the physics the radii must show, and the machinery
(continuation, resume, parallel back ends, bad input) that must not change them."""
import csv
import json
import os
import signal
import threading

import pytest

import uturn_ocp as uo
from uturn_ocp import studies
from uturn_ocp.report import sweep_plots

from helpers import run

NVF = uo.load_problem()


def by_model(result, column="effective_radius"):
    """{model: [value in walking order]} (every point must have solved)."""
    assert not result.failed, result.failed
    return {m: [v for _, v in sorted(pts.items())] for m, pts in studies.table(result, column).items()}


@pytest.fixture(scope="module")
def mass_sweep():
    return studies.run(NVF, [studies.Axis.linspace("vehicle.mass", 300.0, 500.0, 5)])


@pytest.fixture(scope="module")
def cg_sweep():
    return studies.run(NVF, [studies.Axis.linspace("vehicle.cg_height", 0.20, 0.40, 5)])


@pytest.mark.slow
def test_four_wheel_radius_exceeds_the_bicycle_at_every_point(mass_sweep, cg_sweep):
    for result in (mass_sweep, cg_sweep):
        r = by_model(result)
        assert len(r["bicycle"]) == len(r["four_wheel"]) == 5
        assert all(f > b for b, f in zip(r["bicycle"], r["four_wheel"]))
        assert all(q > 1 for q in studies.radius_ratios(result).values())


@pytest.mark.slow
def test_bicycle_ignores_cg_height_and_the_four_wheel_widens_with_it(cg_sweep):
    r = by_model(cg_sweep)
    bicycle = r["bicycle"]
    assert (max(bicycle) - min(bicycle)) / min(bicycle) < 1e-6
    four = r["four_wheel"]
    assert all(b > a for a, b in zip(four, four[1:])), four


@pytest.mark.slow
def test_load_sensitive_tyres_widen_both_turns_with_mass(mass_sweep):
    for model, radii in by_model(mass_sweep).items():
        assert all(b > a for a, b in zip(radii, radii[1:])), (model, radii)


@pytest.mark.slow
def test_load_insensitive_tyres_make_the_models_agree_at_every_point():
    """k_mu = 0: grip is proportional to load, so load transfer costs no axle grip; with the
    transfer on the rear axle (the front's would turn the car through the steered track's
    moment, docs/model.md §7) the models then agree."""
    linear = uo.override(NVF, {"tyre.grip.k_mu": 0.0, "vehicle.load_transfer_front": 1e-6,
                               "vehicle.cg_height": 0.15})  # no rear wheel lifts
    result = studies.run(linear, [studies.Axis.linspace("vehicle.mass", 300.0, 500.0, 3)])
    r = by_model(result)
    for b, f in zip(r["bicycle"], r["four_wheel"]):
        assert f == pytest.approx(b, rel=1e-6)
    t = by_model(result, "final_time")
    for b, f in zip(t["bicycle"], t["four_wheel"]):
        assert f == pytest.approx(b, rel=1e-6)


@pytest.mark.slow
def test_continuation_warm_starts_after_the_first_point():
    chain = studies.run(NVF, [studies.Axis.linspace("vehicle.mass", 300.0, 500.0, 5)],
                        strategy="continuation", starts=1)
    for model in uo.MODELS:
        rows = sorted((r for r in chain.rows if r["model"] == model),
                      key=lambda r: r["point"])
        assert rows[0]["attempts"] == "cold"
        assert all(r["attempts"] == "warm" for r in rows[1:])
        assert sum(r["iterations"] for r in rows[1:]) < 4 * rows[0]["iterations"]


@pytest.mark.slow
def test_warm_continuation_gives_the_cold_optimum():
    """A one-way warm chain (``strategy="continuation"``, the circle start only) warm-starts
    every point after the first, each in fewer IPOPT iterations than a cold solve of that
    point from the same start, and lands where the cold solve does (on a branch free of local
    optima)."""
    axis = studies.Axis.linspace("vehicle.mass", 320.0, 380.0, 3)
    chain = studies.run(NVF, [axis], ["four_wheel"], strategy="continuation", starts=1)
    assert not chain.failed, chain.failed
    rows = sorted(chain.rows, key=lambda r: r["point"])
    assert [r["attempts"] for r in rows] == ["cold", "warm", "warm"]
    assert [r["source"] for r in rows] == ["cold:default", "up", "up"]
    for mass, row in zip(axis.values, rows):
        cold = uo.solve(uo.override(NVF, {"vehicle.mass": mass}), "four_wheel")
        assert cold.success and cold.attempts == ("cold",)
        assert row["effective_radius"] == pytest.approx(cold.effective_radius, rel=1e-6)
        # a warm start keeps its neighbour's scaling, which moves T by ~1e-6 (see below)
        assert row["final_time"] == pytest.approx(cold.final_time, rel=1e-5)
        if row["attempts"] == "warm":
            assert row["iterations"] < cold.iterations, (mass, row["iterations"], cold.iterations)
        else:  # the chain's first point is that very cold solve
            assert row["iterations"] == cold.iterations


@pytest.mark.slow
def test_the_best_strategy_never_keeps_a_worse_optimum_than_continuation():
    """Above about 400 kg a one-way chain follows a branch of optima that is no longer the
    best (docs/sweeps.md); the default strategy (a cold solve from two starts and warm starts
    from both neighbours) finds the faster one at every point and reports where the
    candidates disagreed."""
    axis = studies.Axis.linspace("vehicle.mass", 380.0, 440.0, 7)
    plain = {r["point"]: r for r in studies.run(NVF, [axis], ["bicycle"],
                                               strategy="continuation", starts=1).rows}
    best_run = studies.run(NVF, [axis], ["bicycle"])
    best = {r["point"]: r for r in best_run.rows}
    # the same optimum solved in another scaling (a warm start keeps its neighbour's) moves T
    # by ~1e-6: the steer-rate regulariser's weight relative to T depends on the scale of T
    same = 1e-5
    for i in plain:
        assert best[i]["success"]
        assert best[i]["final_time"] <= plain[i]["final_time"] * (1 + same)
        candidates = dict(c.split("=") for c in best[i]["candidates"].split(";"))
        assert best[i]["final_time"] <= min(map(float, candidates.values())) * (1 + same)
    assert best[6]["final_time"] < 0.97 * plain[6]["final_time"]  # the other branch
    summary = studies.summary(best_run, 7)
    assert summary["disagreements"] == [
        {k: r[k] for k in ("point", "model", "vehicle.mass", "source", "candidates")}
        for r in best_run.rows if r["optima"] > 1]


# --- the walk -------------------------------------------------------------------------------

def test_serpentine_steps_to_a_neighbour_every_time():
    order = studies.serpentine((3, 4))
    assert sorted(order) == [(i, j) for i in range(3) for j in range(4)]
    for a, b in zip(order, order[1:]):
        assert sum(abs(x - y) for x, y in zip(a, b)) == 1


def test_chains_cover_every_point_once():
    for count, segments in ((21, 1), (21, 2), (5, 8), (10, 3)):
        cut = studies.chains(count, segments)
        assert [i for c in cut for i in c] == list(range(count))
        assert all(len(c) > 0 for c in cut)


def test_two_axes_make_the_full_grid_each_point_validated():
    axes = [studies.Axis.linspace("vehicle.mass", 300.0, 400.0, 3),
            studies.Axis("vehicle.cg_height", (0.25, 0.3))]
    pts = studies.points(NVF, axes)
    assert len(pts) == 6
    assert {(p.problem.vehicle.mass, p.problem.vehicle.cg_height) for p in pts} == \
        {(m, h) for m in (300.0, 350.0, 400.0) for h in (0.25, 0.3)}


# --- the command line -----------------------------------------------------------------------

def cli(*args, **kwargs):
    return run("sweep", *args, timeout=600, **kwargs)


@pytest.mark.parametrize("args, words", [
    (["--param", "vehicle.masss=300:500:3"], ["vehicle.masss", "unknown"]),
    (["--param", "vehicle.mass=-100:500:3"], ["vehicle.mass", "-100.0", "sweep point"]),
    (["--param", "vehicle.cg_height=0.2:0.4"], ["START:STOP:COUNT"]),
    (["--param", "vehicle.mass=300:500:0"], ["COUNT"]),
    (["--param", "vehicle.mass=a:500:3"], ["numbers"]),
    (["--values", "vehicle.mass=300,,400"], ["--values vehicle.mass"]),
    (["--values", "tyre.grip.k_mu=0,'x'"], ["tyre.grip.k_mu", "'x'"]),
    ([], ["--param"]),
    (["--param", "vehicle.mass=300:400:2", "--workers", "0"], ["--workers"]),
    (["--param", "vehicle.mass=300:400:2", "--scheduler", "udp://x"], ["--scheduler"]),
])
def test_invalid_sweep_is_one_line_exit_2_before_solving(tmp_path, args, words, cli_here):
    proc = cli_here("sweep", *args, "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for word in words:
        assert word in lines[0]
    assert not (tmp_path / "out" / studies.CSV_NAME).exists()


def test_existing_csv_is_never_overwritten(tmp_path, cli_here):
    (tmp_path / studies.CSV_NAME).write_text("precious\n")
    proc = cli_here("sweep", "--param", "vehicle.mass=300:400:2", "--out", str(tmp_path))
    assert proc.returncode == 2 and "--resume" in proc.stderr
    assert (tmp_path / studies.CSV_NAME).read_text() == "precious\n"


def rows_without_timing(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        for column in studies.TIMING_COLUMNS:
            row.pop(column)
    return sorted(rows, key=lambda r: (r["model"], int(r["point"])))


CUT = ["--param", "vehicle.mass=300:450:4", "-N", "20"]
"""The sweep that is interrupted and resumed: 4 points, both models, 8 rows."""


@pytest.fixture(scope="module")
def whole_sweep(tmp_path_factory):
    """The rows of CUT run to the end, never interrupted (and its figure written)."""
    out = tmp_path_factory.mktemp("whole")
    proc = cli(*CUT, "--out", str(out), "--plot")
    assert proc.returncode == 0, proc.stderr
    assert (out / "sweep_radius.png").is_file()
    return rows_without_timing(out / studies.CSV_NAME)


@pytest.mark.slow
@pytest.mark.parametrize("after", [1, 3])
def test_interrupted_then_resumed_sweep_equals_an_uninterrupted_one(tmp_path, after,
                                                                    whole_sweep):
    """Ctrl-C (SIGINT) after ``after`` of the 8 rows, sent by the sweep itself through its test
    hook (``studies.run.INTERRUPT_AFTER``) so that it comes at that point on any machine:
    exit 130, the finished rows kept, and ``--resume`` completes the rows of a sweep that was
    never interrupted. After one row the up pass of both chains is still under way; after
    three, the way back down."""
    out = tmp_path / "cut"
    proc = cli(*CUT, "--out", str(out), extra_env={studies.INTERRUPT_AFTER: str(after)})
    assert proc.returncode == 130, proc.stderr
    assert "--resume" in proc.stderr
    kept = rows_without_timing(out / studies.CSV_NAME)
    assert len(kept) == after
    summary = json.loads((out / studies.JSON_NAME).read_text())["summary"]
    assert summary["interrupted"] is True and summary["solves_recorded"] == after

    resumed = cli(*CUT, "--out", str(out), "--resume")  # the hook unset: to the end
    assert resumed.returncode == 0, resumed.stderr
    assert rows_without_timing(out / studies.CSV_NAME) == whole_sweep
    summary = json.loads((out / studies.JSON_NAME).read_text())["summary"]
    assert summary["solves_recorded"] == 8 and summary["failed"] == 0


@pytest.mark.slow
def test_resume_refuses_another_sweep_definition(tmp_path):
    assert cli("--param", "vehicle.mass=300:400:2", "--model", "bicycle", "-N", "10",
               "--out", str(tmp_path)).returncode == 0
    proc = cli("--param", "vehicle.mass=300:420:2", "--model", "bicycle", "-N", "10", "--out",
               str(tmp_path), "--resume")
    assert proc.returncode == 2 and "another sweep" in proc.stderr


# --- parallel back ends give the same numbers ----------------------------------------------

@pytest.mark.slow
def test_process_pool_and_dask_cluster_give_the_serial_numbers(tmp_path):
    pytest.importorskip("distributed")
    axes = [studies.Axis.linspace("vehicle.mass", 350.0, 450.0, 4)]
    coarse = {"intervals": 20}  # the machinery is tested, not the mesh
    serial = studies.run(NVF, axes, out=tmp_path / "serial", segments=1, **coarse)
    pool = studies.run(NVF, axes, out=tmp_path / "pool", workers=2, **coarse)
    dask = studies.run(NVF, axes, out=tmp_path / "dask", scheduler="local:2", **coarse)
    expected = rows_without_timing(tmp_path / "serial" / studies.CSV_NAME)
    assert len(expected) == 8
    assert rows_without_timing(tmp_path / "pool" / studies.CSV_NAME) == expected
    assert rows_without_timing(tmp_path / "dask" / studies.CSV_NAME) == expected
    assert not (serial.failed or pool.failed or dask.failed)


# --- figures --------------------------------------------------------------------------------

@pytest.mark.slow
def test_line_figure_marks_wheel_lift_where_the_turn_lifts_a_wheel(tmp_path):
    high = studies.run(NVF, [studies.Axis("vehicle.cg_height", (0.30, 0.50))])
    lifted = [r for r in high.rows if r["limited_by"] == "wheel_lift"]
    assert [r["model"] for r in lifted] == ["four_wheel"]
    assert lifted[0]["vehicle.cg_height"] == 0.50 and lifted[0]["min_wheel_load"] < 5.0
    fig = sweep_plots.line_figure(high)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("wheel lift" in label for label in labels)
    assert fig.axes[1].get_ylabel().startswith("R_eff four-wheel / bicycle")
    assert sweep_plots.write_all(high, tmp_path) == [tmp_path / "sweep_radius.png"]


@pytest.mark.slow
def test_two_axes_give_contour_maps(tmp_path):
    grid = studies.run(NVF, [studies.Axis("vehicle.mass", (350.0, 450.0)),
                           studies.Axis("vehicle.cg_height", (0.25, 0.35))],
                       intervals=20)  # the figure is tested, not the mesh
    fig = sweep_plots.contour_figure(grid)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == [
        "R_eff bicycle [m]", "R_eff four-wheel [m]", "R_eff four-wheel / bicycle [-]"]
    paths = sweep_plots.write_all(grid, tmp_path)
    assert paths == [tmp_path / "sweep_contours.png"] and paths[0].stat().st_size > 10_000


def _pid_and_square(x):
    return os.getpid(), x * x


def _fails(x):
    raise ValueError(f"task {x} failed")


def test_side_by_side_runs_tasks_in_forked_processes_in_order():
    from uturn_ocp.studies.executors import side_by_side
    out = side_by_side(_pid_and_square, [(k,) for k in range(5)], jobs=2)
    assert [sq for _, sq in out] == [0, 1, 4, 9, 16]
    assert os.getpid() not in {pid for pid, _ in out}  # not in this process
    assert side_by_side(_pid_and_square, [(3,)], jobs=2) == [(os.getpid(), 9)]  # one task
    assert side_by_side(_pid_and_square, [(1,), (2,)], jobs=1)[1] == (os.getpid(), 4)
    with pytest.raises(ValueError, match="task 0 failed"):  # the first, in task order
        side_by_side(_fails, [(0,), (1,)], jobs=2)


def _dies_on_one(x):
    if x == 1:
        os.kill(os.getpid(), signal.SIGKILL)  # as the out-of-memory killer would
    return x * x


def test_a_side_by_side_task_whose_process_is_killed_costs_that_task_only():
    """A forked process killed without a word (SIGKILL) does not leave the caller waiting
    for ever: its task's value is lost(task, why), the others are computed; without lost,
    a RuntimeError names the signal."""
    from uturn_ocp.studies.executors import side_by_side
    out = side_by_side(_dies_on_one, [(0,), (1,), (2,)], jobs=2,
                       lost=lambda task, why: ("lost", task, why))
    assert out[0] == 0 and out[2] == 4
    assert out[1][:2] == ("lost", (1,)) and "signal 9" in out[1][2], out[1]
    with pytest.raises(RuntimeError, match="killed by signal 9"):
        side_by_side(_dies_on_one, [(0,), (1,)], jobs=2)


def _bad_input(x):
    raise uo.ProblemError("vehicle.mass", x, "must be > 0", "car.yaml")


def test_a_problem_error_in_a_forked_task_arrives_whole():
    """Our errors pickle by their fields: a task's ProblemError reaches the caller with its
    path, value and source (unpicklable, a process pool would never return)."""
    import pickle
    from uturn_ocp.studies.executors import side_by_side
    for error in (uo.ProblemError("a.b", 3, "must be < 2", "f.yaml"),
                  uo.ArgumentError("workers", 0, "must be >= 1")):
        again = pickle.loads(pickle.dumps(error))
        assert type(again) is type(error) and str(again) == str(error)
    with pytest.raises(uo.ProblemError) as info:
        side_by_side(_bad_input, [(-1.0,), (-2.0,)], jobs=2)
    assert info.value.path == "vehicle.mass" and info.value.source == "car.yaml"
    assert info.value.value == -1.0


class _Unpicklable(Exception):
    """Pickles under no pickler: it holds a lock (tblib, which dask installs, would otherwise
    pickle an exception whatever its __init__)."""

    def __init__(self, a, b):
        super().__init__(f"{a} and {b}")
        self.lock = threading.Lock()


def _raises_unpicklable(x):
    raise _Unpicklable(x, 2 * x)


def test_an_unpicklable_error_in_a_forked_task_is_raised_not_waited_for():
    from uturn_ocp.studies.executors import side_by_side
    with pytest.raises(RuntimeError, match="_Unpicklable: 1 and 2"):
        side_by_side(_raises_unpicklable, [(1,), (5,)], jobs=2)
