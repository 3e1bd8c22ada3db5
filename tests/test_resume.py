"""A resumed sweep skips what sweep.csv holds: a finished sweep resumed solves nothing, and a
torn last row is cut off and only its point solved again (counted solves, in this process)."""
from __future__ import annotations

import shutil

import pytest

import uturn_ocp as uo
from uturn_ocp import studies
from uturn_ocp.solve import strategies
from uturn_ocp.studies import CSV_NAME, store

NVF = uo.load_problem()
AXES = [studies.Axis.linspace("vehicle.mass", 300.0, 400.0, 2)]


@pytest.fixture
def solves(monkeypatch):
    """The solves a sweep asks for, by kind (``strategies`` is where every point's solve
    starts: the cold multistart and the warm retries)."""
    counted = {"cold": 0, "warm": 0}
    cold, warm = strategies.solve_starts, strategies.solve_robust

    def solve_starts(*args, **kwargs):
        counted["cold"] += 1
        return cold(*args, **kwargs)

    def solve_robust(*args, **kwargs):
        counted["warm"] += (args[3] if len(args) > 3 else kwargs.get("warm")) is not None
        return warm(*args, **kwargs)

    monkeypatch.setattr(strategies, "solve_starts", solve_starts)
    monkeypatch.setattr(strategies, "solve_robust", solve_robust)
    return counted


def sweep(out, resume=False):
    return studies.run(NVF, AXES, models=("bicycle",), out=out, intervals=10, starts=1,
                       resume=resume)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """The directory of a finished two-point sweep."""
    out = tmp_path_factory.mktemp("finished")
    assert not sweep(out).failed
    return out


@pytest.fixture
def copied(finished, tmp_path):
    shutil.copytree(finished, tmp_path / "s")
    return tmp_path / "s"


def test_a_finished_sweep_resumed_solves_nothing(copied, solves):
    tmp_path = copied
    before = (tmp_path / CSV_NAME).read_bytes()
    again = sweep(tmp_path, resume=True)
    assert solves == {"cold": 0, "warm": 0}
    assert (tmp_path / CSV_NAME).read_bytes() == before
    assert [r["point"] for r in again.rows] == [0, 1] and not again.interrupted


def test_a_torn_last_row_is_cut_and_only_its_point_solved_again(copied, solves):
    tmp_path = copied
    lines = (tmp_path / CSV_NAME).read_text().splitlines(keepends=True)
    torn = int(lines[-1].split(",")[0])
    (tmp_path / CSV_NAME).write_text("".join(lines[:-1]) + lines[-1][:25])
    again = sweep(tmp_path, resume=True)
    # the finished chain kept no state: the torn point starts cold, like a chain's first
    assert solves == {"cold": 1, "warm": 0}
    rows = store.read_csv(tmp_path / CSV_NAME)
    assert sorted(r["point"] for r in rows) == [0, 1] and rows[-1]["point"] == torn
    assert all(r["success"] for r in again.rows)
