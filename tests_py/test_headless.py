"""Headless runs: `hexpilot fly` flies every mission in examples/ from takeoff to landing and
exits 0 only if it completed outside every no-flight zone; `plan` and `smooth` write their
contract JSON; recorded .tlog files (fly --tlog and run --tlog) are readable by pymavlink's
mavlogdump.py."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

import hexpilot_test as ht
from hexpilot_test import hexpilot_bin, wait_for

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted(p for p in (ROOT / "examples").iterdir() if p.suffix in (".plan", ".waypoints"))
MAVLOGDUMP = Path(sys.executable).parent / "mavlogdump.py"


def run_cli(*args, timeout=300):
    return subprocess.run([str(hexpilot_bin()), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def mavlogdump(tlog: Path, *types: str) -> list[str]:
    cmd = [sys.executable, str(MAVLOGDUMP)]
    if types:
        cmd += ["--types", ",".join(types)]
    out = subprocess.run(cmd + [str(tlog)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return [line for line in out.stdout.splitlines() if line.strip()]


def test_examples_are_there():
    assert len([p for p in EXAMPLES if p.suffix == ".plan"]) >= 3
    assert any(p.suffix == ".waypoints" for p in EXAMPLES)


@pytest.mark.parametrize("mission", EXAMPLES, ids=lambda p: p.name)
def test_fly_completes_every_example(mission, tmp_path):
    report_path, tlog = tmp_path / "report.json", tmp_path / "flight.tlog"
    r = run_cli("fly", mission, "--report", report_path, "--tlog", tlog, "--svg", tmp_path / "f.svg")
    assert r.returncode == 0, f"{mission.name}: {r.stdout}\n{r.stderr}"
    report = json.loads(report_path.read_text())
    assert report["completed"] is True
    assert report["zone_violations"] == 0
    assert report["distance_m"] > 100
    assert report["speedup"] > 1.0
    seqs = {i["seq"] for i in report["items"]}
    n_items = len(mavlogdump(tlog, "MISSION_ITEM_REACHED"))
    assert n_items == len(report["items"]) and len(seqs) > 1, report["items"]
    assert (tmp_path / "f.svg").read_text().startswith("<svg")


def test_fly_tlog_reads_in_mavlogdump(tmp_path):
    tlog = tmp_path / "short.tlog"
    assert run_cli("fly", ROOT / "examples" / "short_hop.plan", "--tlog", tlog).returncode == 0
    lines = mavlogdump(tlog, "HEARTBEAT", "GLOBAL_POSITION_INT")
    assert any("HEARTBEAT" in l and "autopilot : 12" in l for l in lines), lines[:3]
    alts = [int(l.split("relative_alt : ")[1].split(",")[0]) for l in lines if "GLOBAL_POSITION_INT" in l]
    assert max(alts) > 20_000, "the tlog shows the vehicle climbing above 20 m"


def test_fly_refuses_a_missing_file_readably(tmp_path):
    r = run_cli("fly", tmp_path / "nope.plan")
    assert r.returncode != 0
    assert "nope.plan" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_plan_and_smooth_write_their_contracts(tmp_path):
    mission = ROOT / "examples" / "nfz_detour.plan"
    r = run_cli("plan", mission, "--out", tmp_path / "plan.json", "--svg", tmp_path / "plan.svg")
    assert r.returncode == 0, r.stderr
    plan = json.loads((tmp_path / "plan.json").read_text())
    point_keys = {"lat", "lon", "alt_m", "level", "heading_deg", "maneuver", "speed_min_mps",
                  "speed_max_mps", "speed_mps", "t_s"}
    assert point_keys <= set(plan["points"][0]) and len(plan["points"]) > 10
    assert {"accel_mps2", "decel_mps2", "cell_m", "level_m"} <= set(plan["limits"])
    assert {"expansions", "plan_ms", "length_m", "duration_s"} <= set(plan["stats"])
    r = run_cli("smooth", mission, "--out", tmp_path / "traj.json", "--svg", tmp_path / "traj.svg")
    assert r.returncode == 0, r.stderr
    traj = json.loads((tmp_path / "traj.json").read_text())
    sample_keys = {"t_s", "lat", "lon", "alt_m", "vn_mps", "ve_mps", "vd_mps", "roll_deg",
                   "pitch_deg", "yaw_deg"}
    assert sample_keys <= set(traj["samples"][0]) and len(traj["samples"]) > 10
    assert {"smooth_ms", "max_cross_track_m", "duration_s"} <= set(traj["stats"])


def test_run_tlog_records_packets_in_and_out(vehicle_factory, tmp_path):
    tlog = tmp_path / "run.tlog"
    v = vehicle_factory(speedup=1.0, extra_args=["--tlog", str(tlog)])
    ht.command_long(v.gcs, v.sysid, 512, (148, 0, 0, 0, 0, 0, 0), target_component=1)
    wait_for(v.gcs, "AUTOPILOT_VERSION", 3.0)
    v.stop_clean()
    lines = mavlogdump(tlog)
    assert any("COMMAND_LONG" in l for l in lines), "the incoming command is recorded"
    assert any("AUTOPILOT_VERSION" in l for l in lines), "the reply is recorded"
    assert sum("HEARTBEAT" in l for l in lines) >= 1


def test_the_small_airframe_flies_the_zone_mission(tmp_path):
    """Both airframes fly the default missions: the 5 kg overlay (params/airframe_small.params)."""
    report_path = tmp_path / "small.json"
    r = run_cli("fly", ROOT / "examples" / "nfz_detour.plan", "--params", ROOT / "params" / "airframe_small.params",
                "--report", report_path)
    assert r.returncode == 0, r.stdout + r.stderr
    report = json.loads(report_path.read_text())
    assert report["completed"] and report["zone_violations"] == 0
