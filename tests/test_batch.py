"""`octolink batch` on the real binary: reproducibility, shards + merge byte for byte, the plan,
replay, progress lines, and bad input (exit 2, the problem named, nothing written)."""

from __future__ import annotations

import csv
import json
import random
import shlex

import pytest

from batchlib import REPO, octolink, tree_bytes, write_spec


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    """One whole-campaign run in its own directory (spec path relative to the run directory)."""
    d = tmp_path_factory.mktemp("batch")
    write_spec(d)
    p = octolink("batch", "spec.toml", "--out", "single", "--jobs", "2", cwd=d)
    assert p.returncode == 0, p.stderr
    return d, p


def test_single_run_writes_rows_report_and_figures(single):
    d, p = single
    out = d / "single"
    r = rows(out / "results.csv")
    assert [int(x["index"]) for x in r] == list(range(24))
    assert {x["status"] for x in r} == {"ok"}
    assert {x["controller.kind"] for x in r[:12]} == {"geometric"}
    assert {x["controller.kind"] for x in r[12:]} == {"passivity"}
    masses = [float(x["plant.mass_kg"]) for x in r]
    assert all(1.2 <= m <= 1.8 for m in masses) and len(set(masses)) == 24
    assert {x["plant.initial_position_error_ned_m[1]"] for x in r} <= {"-0.05", "0", "0.05"}
    for x in r:
        assert float(x["sim_time_s"]) == pytest.approx(2.0)
        # pass = stable and the threshold met, recomputed here from the row.
        ok = x["stable"] == "true" and float(x["max_position_error_m"]) <= 0.06
        assert x["pass"] == ("true" if ok else "false")
    assert "wall_time_s" not in r[0] and "real_time_factor" not in r[0]
    report = (out / "report.md").read_text()
    n_pass = sum(x["pass"] == "true" for x in r)
    assert f"**{n_pass} of 24 samples pass" in report
    assert "octolink batch replay spec.toml --index" in report
    pngs = sorted(f.name for f in out.glob("*.png"))
    assert "hist_max_position_error_m.png" in pngs and "scatter_plant_mass_kg.png" in pngs
    for f in pngs:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Progress: plain lines on stderr (not a terminal), nothing of it on stdout.
    assert "batch: 24/24 (100%)" in p.stderr
    assert "batch:" not in p.stdout and "24 samples" in p.stdout


def test_same_spec_and_seed_give_identical_results(single, tmp_path):
    d, _ = single
    again = octolink("batch", "spec.toml", "--out", tmp_path / "again", "--jobs", "1", cwd=d)
    assert again.returncode == 0, again.stderr
    assert tree_bytes(tmp_path / "again") == tree_bytes(d / "single")
    # Another seed draws other values.
    write_spec(tmp_path, seed=12)
    other = octolink("batch", "spec.toml", "--out", "other", cwd=tmp_path)
    assert other.returncode == 0, other.stderr
    a = rows(d / "single" / "results.csv")
    b = rows(tmp_path / "other" / "results.csv")
    assert [x["plant.mass_kg"] for x in a] != [x["plant.mass_kg"] for x in b]


def test_shards_and_merge_equal_a_single_run(single):
    d, _ = single
    dirs = []
    for i in range(3):
        p = octolink("batch", "run", "spec.toml", "--shard", f"{i}/3", "--out", f"shard-{i}",
                     "--jobs", "1", cwd=d)
        assert p.returncode == 0, p.stderr
        assert sorted(f.name for f in (d / f"shard-{i}").iterdir()) == ["batch.json", "results.csv"]
        dirs.append(f"shard-{i}")
    random.Random(3).shuffle(dirs)
    m = octolink("batch", "merge", *dirs, "--out", "merged", cwd=d)
    assert m.returncode == 0, m.stderr
    single_files = tree_bytes(d / "single")
    merged_files = tree_bytes(d / "merged")
    assert sorted(merged_files) == sorted(single_files)
    for name, data in single_files.items():
        assert merged_files[name] == data, name


def test_merge_refuses_gaps_overlaps_and_foreign_shards(single, tmp_path):
    d, _ = single
    for i in range(2):
        assert octolink("batch", "run", "spec.toml", "--shard", f"{i}/2", "--out",
                        f"half-{i}", cwd=d).returncode == 0
    write_spec(d, seed=99, name="other.toml")
    assert octolink("batch", "run", "other.toml", "--shard", "1/2", "--out", "foreign-1",
                    cwd=d).returncode == 0
    (d / "empty").mkdir(exist_ok=True)
    (d / "corrupt").mkdir(exist_ok=True)
    (d / "corrupt" / "batch.json").write_bytes((d / "half-1" / "batch.json").read_bytes())
    lines = (d / "half-1" / "results.csv").read_text().splitlines(keepends=True)
    (d / "corrupt" / "results.csv").write_text("".join(lines[:3]) + "13,1,2\n")
    cases = {
        "not a shard": ["half-0", "empty"],
        "corrupt": ["half-0", "corrupt"],
        "missing": ["half-0"],
        "twice": ["half-0", "half-0", "half-1"],
        "another campaign": ["half-0", "foreign-1"],
    }
    for why, dirs in cases.items():
        out = tmp_path / why.replace(" ", "-")
        p = octolink("batch", "merge", *dirs, "--out", out, cwd=d)
        assert p.returncode == 2, (why, p.stderr)
        assert "merge:" in p.stderr, p.stderr
        assert not out.exists(), why


def test_plan_lists_samples_and_runnable_shard_commands(single, tmp_path):
    d, _ = single
    p = octolink("batch", "plan", "spec.toml", cwd=d)
    assert p.returncode == 0, p.stderr
    lines = [json.loads(x) for x in p.stdout.splitlines()]
    assert [x["index"] for x in lines] == list(range(24))
    r = rows(d / "single" / "results.csv")
    for line, row in zip(lines, r):
        assert float(row["plant.mass_kg"]) == line["values"]["plant.mass_kg"]
        assert line["values"]["controller.kind"] == row["controller.kind"]
    s = octolink("batch", "plan", "spec.toml", "--shards", "2", "--out", tmp_path / "plan", cwd=d)
    shards = [json.loads(x) for x in s.stdout.splitlines()]
    assert [(x["first"], x["end"]) for x in shards] == [(0, 12), (12, 24)]
    dirs = []
    for x in shards:
        cmd = shlex.split(x["command"])
        assert cmd[0] == "octolink"
        q = octolink(*cmd[1:], cwd=d)
        assert q.returncode == 0, q.stderr
        dirs.append(cmd[-1])
    m = octolink("batch", "merge", *dirs, "--out", tmp_path / "plan-merged", cwd=d)
    assert m.returncode == 0, m.stderr
    assert tree_bytes(tmp_path / "plan-merged") == tree_bytes(d / "single")


def test_replay_reproduces_the_row(single, tmp_path):
    d, _ = single
    r = rows(d / "single" / "results.csv")
    worst = max(r, key=lambda x: float(x["max_position_error_m"]))
    k = worst["index"]
    report = (d / "single" / "report.md").read_text()
    cmd = f"octolink batch replay spec.toml --index {k} --out out/replay-{k}"
    assert cmd in report
    p = octolink(*shlex.split(cmd)[1:], cwd=d)
    assert p.returncode == 0, p.stderr
    out = d / "out" / f"replay-{k}"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("max_position_error_m", "rms_position_error_m", "final_position_error_m",
                "max_attitude_error", "hover_thrust_n"):
        assert float(worst[key]) == summary[key], key
    assert (out / "timeseries.csv").exists() and (out / "scenario.toml").exists()
    assert f'mass_kg = {float(worst["plant.mass_kg"])!r}' in (out / "scenario.toml").read_text()
    assert octolink("batch", "replay", "spec.toml", "--index", "24", "--out", tmp_path / "x",
                    cwd=d).returncode == 2
    assert not (tmp_path / "x").exists()


BAD = {
    "unknown key": ('[dispersion.plant]\nmass_kgg = { uniform = { min = 1, max = 2 } }\n',
                    "dispersion.plant.mass_kgg"),
    "negative sigma": ('[dispersion.plant]\nmotor_time_constant_s = { normal = { mean = 0.01, sigma = -0.1 } }\n',
                       "sigma >= 0"),
    "unknown metric": ('[[threshold]]\nmetric = "wall_time_s"\nmax = 1.0\n', "threshold[1]"),
    "out of range": ('[dispersion.plant]\nmotor_time_constant_s = { uniform = { min = -1.0, max = 0.1 } }\n',
                     "dispersion.plant.motor_time_constant_s"),
}


@pytest.mark.parametrize("case", sorted(BAD) + ["zero samples"])
@pytest.mark.parametrize("form", ["batch", "run", "plan"])
def test_bad_input_exits_2_naming_it_and_writes_nothing(tmp_path, case, form):
    if case == "zero samples":
        spec = write_spec(tmp_path)
        spec.write_text(spec.read_text().replace("samples = 12", "samples = 0"))
        needle = "samples must be >= 1"
    else:
        extra, needle = BAD[case]
        spec = write_spec(tmp_path, extra=extra)
    out = tmp_path / "out"
    args = {
        "batch": ["batch", spec, "--out", out],
        "run": ["batch", "run", spec, "--shard", "0/2", "--out", out],
        "plan": ["batch", "plan", spec, "--shards", "2", "--out", out],
    }[form]
    p = octolink(*args)
    assert p.returncode == 2, p.stderr
    assert needle in p.stderr, p.stderr
    assert p.stdout == ""
    assert not out.exists()
    assert sorted(f.name for f in tmp_path.iterdir()) == ["spec.toml"]


@pytest.mark.parametrize("content", [None, b"\xff\xfe\x00garbage", b"samples = [1, 2"])
def test_unreadable_or_garbage_spec_exits_2(tmp_path, content):
    spec = tmp_path / "spec.toml"
    if content is not None:
        spec.write_bytes(content)
    p = octolink("batch", spec, "--out", tmp_path / "out")
    assert p.returncode == 2, p.stderr
    assert "octolink: error: batch:" in p.stderr and "panicked" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_sweep_reports_progress_lines(tmp_path):
    p = octolink("sweep", "--orders", "1", "--poles", "500", "--out", tmp_path / "sweep", cwd=REPO)
    assert p.returncode == 0, p.stderr
    assert "sweep: 1/1 (100%)" in p.stderr
    assert "sweep:" not in p.stdout
