"""``touchframe batch`` on real Dask clusters (no mocks): a LocalCluster of 2 worker processes,
a scheduler and a worker started as separate processes on the loopback, and Ctrl-C.

The cohort is made from the sample: the same ventricles with a different bundle each (so each
picture differs), plus one subject whose NIfTI is corrupt, which must fail alone with its reason.
Sizes are tiny (96x72, ssaa 1): a run is the cluster's start-up and a second of rendering.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from renderers.png import read_png
from touchframe.commands.main import main

SAMPLE = Path(__file__).resolve().parents[1] / "touchframe" / "sample"
FAST = ("--size", "96x72", "--ssaa", "1")
BUNDLES = {"sub-01": "af_l.trk", "sub-02": "cst_r.trk", "sub-03": "cc_forceps_major.tck"}

pytestmark = pytest.mark.gl


def _cohort(root: Path) -> Path:
    """root/data: copies of the sample's files (so a test may touch them); root/cohort.csv."""
    data = root / "data"
    data.mkdir()
    for name in ("ventricles.nii.gz", *BUNDLES.values()):
        shutil.copy(SAMPLE / name, data / name)
    (data / "broken.nii.gz").write_bytes(b"\x1f\x8b this is not a NIfTI")
    rows = [f"{sid},data/ventricles.nii.gz data/{bundle},{30 + i}"
            for i, (sid, bundle) in enumerate(BUNDLES.items())]
    rows.append("sub-bad,data/ventricles.nii.gz data/broken.nii.gz,50")
    manifest = root / "cohort.csv"
    manifest.write_text("subject,scene,age\n" + "\n".join(rows) + "\n")
    return manifest


def _results(out: Path) -> dict:
    return json.loads((out / "results.json").read_text())


def _by_subject(results: dict) -> dict[str, dict]:
    return {r["subject"]: r for r in results["tasks"]}


def _image(path: Path) -> np.ndarray:
    image, dpi = read_png(path.read_bytes())
    assert dpi == pytest.approx(300.0, rel=1e-3)
    return image


@pytest.mark.slow  # four batch runs (three clusters started), ~13 s on 2 cores
def test_a_cohort_on_a_local_cluster_fails_one_subject_alone_and_reruns_only_what_changed(tmp_path, capsys):
    manifest = _cohort(tmp_path)
    out = tmp_path / "figures"
    argv = ["batch", str(manifest), "--out", str(out), "--workers", "2", *FAST]

    assert main(argv) == 1  # one subject failed
    err = capsys.readouterr().err
    assert "on 2 workers (local cluster)" in err and "[4/4] 1 failed" in err
    results = _results(out)
    tasks = _by_subject(results)
    assert [r["subject"] for r in results["tasks"]] == [*BUNDLES, "sub-bad"]  # manifest order
    assert results["counts"] == {"done": 3, "skipped": 0, "failed": 1} and results["workers"] == 2
    bad = tasks["sub-bad"]
    assert bad["status"] == "failed" and "broken.nii.gz" in bad["reason"] and "\n" not in bad["reason"]
    assert not (out / "sub-bad.png").exists()
    images = {}
    for sid in BUNDLES:
        record = tasks[sid]
        assert record["status"] == "done" and record["seconds"] > 0 and record["worker"] is not None
        assert record["columns"] == {"age": str(30 + list(BUNDLES).index(sid))}
        images[sid] = _image(out / f"{sid}.png")
        assert images[sid].shape[:2] == (72, 96) and (images[sid] < 128).any()  # ink drawn
    assert len({t["worker"] for t in results["tasks"]}) == 2  # both processes worked
    assert not np.array_equal(images["sub-01"], images["sub-02"])  # a different bundle each
    assert not np.array_equal(images["sub-01"], images["sub-03"])
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []  # no temp files
    sheet = (out / "index.html").read_text()
    assert all(f'src="{sid}.png"' in sheet for sid in BUNDLES)
    assert 'class="failed"' in sheet and "broken.nii.gz" in sheet

    # the same command again: the three pictures are skipped, only the failure is tried again
    stamps = {sid: (out / f"{sid}.png").stat().st_mtime_ns for sid in BUNDLES}
    assert main(argv) == 1
    again = _by_subject(_results(out))
    assert [again[sid]["status"] for sid in BUNDLES] == ["skipped"] * 3
    assert again["sub-bad"]["status"] == "failed"
    assert {sid: (out / f"{sid}.png").stat().st_mtime_ns for sid in BUNDLES} == stamps

    # the NIfTI fixed and one bundle edited: those two render, the rest is skipped, exit 0
    shutil.copy(SAMPLE / "ventricles.nii.gz", tmp_path / "data" / "broken.nii.gz")
    bundle = tmp_path / "data" / BUNDLES["sub-02"]
    os.utime(bundle, ns=(bundle.stat().st_atime_ns, bundle.stat().st_mtime_ns + 10**9))
    capsys.readouterr()
    assert main(argv) == 0
    last = _by_subject(_results(out))
    assert {sid: r["status"] for sid, r in last.items()} == {
        "sub-01": "skipped", "sub-02": "done", "sub-03": "skipped", "sub-bad": "done"}
    assert _image(out / "sub-bad.png").shape[:2] == (72, 96)
    assert "2 done, 2 skipped, 0 failed" in capsys.readouterr().out

    # a changed option is a new picture for everyone; all skipped needs no cluster at all
    assert main([*argv, "--dpi", "150"]) == 0
    assert _results(out)["counts"] == {"done": 4, "skipped": 0, "failed": 0}
    assert main([*argv, "--dpi", "150"]) == 0
    assert "already made" in capsys.readouterr().out


@pytest.mark.parametrize(("header", "rows", "flags", "says"), [
    ("subject,file", ["s1,sample"], (), "needs the columns subject and scene"),
    ("subject,scene", ["s1,sample", "s1,sample"], (), "'s1' again (first on line 2)"),
    ("subject,scene", ["../up,sample"], (), "cannot be a file name"),
    ("subject,scene", [], (), "no subjects"),
    ("subject,scene", ["s1,sample"], ("--size", "9"), "--size must be WxH"),
    ("subject,scene", ["s1,sample"], ("--ssaa", "9"), "--ssaa must be 1.."),
    ("subject,scene", ["s1,sample"], ("--workers", "0"), "--workers must be at least 1"),
    ("subject,scene", ["s1,sample"], ("--camera", "nope.json"), "no such file"),
    ("subject,scene", ["s1,sample"], ("--renderer", "nope"), "--renderer 'nope': unknown"),
])
def test_usage_errors_are_one_line_and_exit_2_before_any_cluster(tmp_path, capsys, header, rows, flags, says):
    manifest = tmp_path / "m.csv"
    manifest.write_text("\n".join([header, *rows]) + "\n")
    assert main(["batch", str(manifest), "--out", str(tmp_path / "out"), *flags]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err


def test_a_participants_tsv_with_a_pattern_names_each_subjects_files(tmp_path):
    """``{subject}`` is the BIDS label (no ``sub-``) whether the id is written ``sub-01`` or ``02``;
    the id itself stays as written."""
    from touchframe.commands.cohort.manifest import read_manifest

    (tmp_path / "participants.tsv").write_text("participant_id\tage\tsex\nsub-01\t31\tF\n02\t40\tM\n")
    subjects = read_manifest(tmp_path / "participants.tsv",
                             "derivatives/sub-{subject}/T1w.nii.gz 'tracts/sub-{subject} af.trk'")
    assert [s.id for s in subjects] == ["sub-01", "02"]
    assert subjects[0].items == (str(tmp_path / "derivatives" / "sub-01" / "T1w.nii.gz"),
                                 str(tmp_path / "tracts" / "sub-01 af.trk"))
    assert subjects[1].items == (str(tmp_path / "derivatives" / "sub-02" / "T1w.nii.gz"),
                                 str(tmp_path / "tracts" / "sub-02 af.trk"))
    assert subjects[0].columns == {"age": "31", "sex": "F"}


def test_a_bids_folder_renders_with_the_helps_pattern_and_keeps_the_ids_as_written(tmp_path, capsys):
    """A BIDS-shaped dataset (participants.tsv, sub-XX/anat, sub-XX/dwi) with the pattern the help
    shows: no ``sub-sub-01`` paths; the pictures are named by ``participant_id`` as written."""
    bids = tmp_path / "bids"
    for label, bundle in (("01", "af_l.trk"), ("02", "cst_r.trk")):
        (bids / f"sub-{label}" / "anat").mkdir(parents=True)
        (bids / f"sub-{label}" / "dwi").mkdir()
        shutil.copy(SAMPLE / "ventricles.nii.gz", bids / f"sub-{label}" / "anat" / f"sub-{label}_T1w.nii.gz")
        shutil.copy(SAMPLE / bundle, bids / f"sub-{label}" / "dwi" / f"sub-{label}_af.trk")
    (bids / "dataset_description.json").write_text('{"Name": "t", "BIDSVersion": "1.9.0"}')
    (bids / "participants.tsv").write_text("participant_id\tage\nsub-01\t31\n02\t40\n")
    out = tmp_path / "figs"
    pattern = "sub-{subject}/anat/sub-{subject}_T1w.nii.gz sub-{subject}/dwi/sub-{subject}_af.trk"
    assert main(["batch", str(bids / "participants.tsv"), "--pattern", pattern, "--out", str(out),
                 "--workers", "1", "--size", "64x48", "--ssaa", "1"]) == 0, capsys.readouterr().err
    results = _results(out)
    assert [(r["subject"], r["status"], r["image"]) for r in results["tasks"]] == [
        ("sub-01", "done", "sub-01.png"), ("02", "done", "02.png")]
    assert results["tasks"][1]["columns"] == {"age": "40"}
    err = capsys.readouterr().err
    assert "[1/2]" in err and "[2/2]" in err and "\r" not in err  # lines, and no bar off a terminal
    assert not np.array_equal(_image(out / "sub-01.png"), _image(out / "02.png"))


def test_a_terminal_gets_one_bar_over_the_tasks_and_every_task_line_stays(tmp_path, monkeypatch):
    """On a terminal: the bar (``batch [...] n/2 tasks``) is redrawn under the per-task lines, which
    stay whole on stderr, one per finished task; the bar is cleared at the end."""
    import io

    from touchframe import progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    manifest = tmp_path / "two.csv"
    bundles = list(BUNDLES.values())[:2]
    manifest.write_text("subject,scene\n" + "".join(
        f"s{i},{SAMPLE / 'ventricles.nii.gz'} {SAMPLE / bundle}\n" for i, bundle in enumerate(bundles)))
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    stream = Tty()
    monkeypatch.setattr(progress.sys, "stderr", stream)
    assert main(["batch", str(manifest), "--out", str(tmp_path / "out"), "--workers", "1",
                 "--size", "64x48", "--ssaa", "1"]) == 0
    text = stream.getvalue()
    lines = [line.rsplit("\r", 1)[-1] for line in text.split("\n")]
    tasks = [line for line in lines if line.startswith("[")]
    assert sorted(t.split("  ")[1].split(":")[0] for t in tasks) == ["s0", "s1"]  # whole lines, one each
    bars = [part.split("] ")[-1].strip() for part in text.replace("\n", "\r").split("\r")
            if part.startswith("batch [")]
    assert bars[-1] == "2/2 tasks" and "1/2 tasks" in bars and text.endswith("\r")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "dask", *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


def test_an_existing_scheduler_on_the_loopback_gets_the_tasks(tmp_path, capsys):
    from distributed import Client

    manifest = tmp_path / "one.csv"
    manifest.write_text(f"subject,scene\nsub-01,{SAMPLE / 'ventricles.nii.gz'} {SAMPLE / 'af_l.trk'}\n")
    address = f"tcp://127.0.0.1:{_free_port()}"
    scheduler = _dask("scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                      "--no-dashboard")
    worker = None
    try:
        worker = _dask("worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                       "--name", "the-worker", "--host", "127.0.0.1")
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=60)
        with Client(address, timeout="60s") as client:
            worker_address = next(iter(client.scheduler_info()["workers"]))
        out = tmp_path / "out"
        given = address.removeprefix("tcp://")  # host:port, as a user types it: tcp is the default
        assert main(["batch", str(manifest), "--out", str(out), "--scheduler", given,
                     "--view", "left", "--view", "top", *FAST]) == 0
        results = _results(out)
        assert results["scheduler"] == address and results["workers"] == 1  # the scheduler's own form
        assert [(r["view"], r["status"], r["worker"], r["worker_address"]) for r in results["tasks"]] == [
            ("left", "done", "the-worker", worker_address), ("top", "done", "the-worker", worker_address)]
        assert worker_address.startswith("tcp://127.0.0.1:")
        left, top = _image(out / "sub-01_left.png"), _image(out / "sub-01_top.png")
        assert not np.array_equal(left, top)
        assert given in capsys.readouterr().err
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                _stop(proc)


def test_an_unreachable_scheduler_is_a_usage_error(tmp_path, capsys):
    manifest = tmp_path / "m.csv"
    manifest.write_text("subject,scene\ns1,sample\n")
    from touchframe.commands.cohort import cluster

    timeout, cluster.CONNECT_TIMEOUT_S = cluster.CONNECT_TIMEOUT_S, 1.0
    try:
        assert main(["batch", str(manifest), "--out", str(tmp_path / "o"),
                     "--scheduler", f"tcp://127.0.0.1:{_free_port()}"]) == 2
    finally:
        cluster.CONNECT_TIMEOUT_S = timeout
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot reach the scheduler" in err[0]


def test_ctrl_c_keeps_finished_images_leaves_no_partial_file_and_closes_the_cluster(tmp_path):
    """Ctrl-C after the first picture: the workers ignore it (no traceback of theirs), the client
    cancels, closes the cluster and exits 130; every picture on disk is whole and recorded."""
    rows = [f"k{i},{SAMPLE / 'ventricles.nii.gz'} {SAMPLE / 'af_l.trk'}" for i in range(12)]
    manifest = tmp_path / "many.csv"
    manifest.write_text("subject,scene\n" + "\n".join(rows) + "\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "touchframe", "batch", str(manifest), "--out", str(out),
                              "--workers", "2", *FAST], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("*.png")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the workers get it too
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr
    results = _results(out)
    assert results["interrupted"] is True and 1 <= len(results["tasks"]) < 12
    for record in results["tasks"]:
        assert record["status"] == "done"
        assert _image(out / record["image"]).shape[:2] == (72, 96)
    assert sorted(p.name for p in out.glob("*.png")) == sorted(r["image"] for r in results["tasks"])
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
    assert "not run (interrupted)" in stdout
    assert _gone_soon(proc.pid)  # the cluster's processes ended with it


def test_a_worker_killed_mid_batch_is_survived_and_every_subject_is_done_once(tmp_path):
    """A worker process of the real LocalCluster SIGKILLed after the first picture (8 tasks on 2
    workers: both are busy): the scheduler reschedules its task, the nanny starts a new worker,
    and the batch ends with every subject done exactly once (one record, one progress line, one
    whole picture each), exit 0."""
    bundles = list(BUNDLES.values())
    rows = [f"k{i},{SAMPLE / 'ventricles.nii.gz'} {SAMPLE / bundles[i % 3]}" for i in range(8)]
    manifest = tmp_path / "eight.csv"
    manifest.write_text("subject,scene\n" + "\n".join(rows) + "\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "touchframe", "batch", str(manifest), "--out", str(out),
                             "--workers", "2", "--size", "64x48", "--ssaa", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("*.png")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
        workers = _workers(proc.pid)
        assert len(workers) == 2, workers
        os.kill(workers[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, stderr
    assert workers[0] not in _in_session(proc.pid) and "Traceback" not in stderr
    results = _results(out)
    assert [(r["subject"], r["status"]) for r in results["tasks"]] == [(f"k{i}", "done") for i in range(8)]
    assert results["counts"] == {"done": 8, "skipped": 0, "failed": 0}
    lines = [line for line in stderr.splitlines() if line.startswith("[")]
    assert sorted(line.split("  ", 1)[1].split(":")[0] for line in lines) == [f"k{i}" for i in range(8)]
    for record in results["tasks"]:
        assert record["worker_address"].startswith("tcp://127.0.0.1:")
        assert _image(out / record["image"]).shape[:2] == (48, 64)
    assert sorted(p.name for p in out.glob("*.png")) == [f"k{i}.png" for i in range(8)]
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
    assert "8 done, 0 skipped, 0 failed" in stdout


def _workers(session: int) -> list[int]:
    """The worker processes of a local cluster in a session: the nannies' spawned children."""
    found = []
    for pid in _in_session(session):
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmdline:
            found.append(pid)
    return sorted(found)


def _in_session(session: int) -> list[int]:
    """The processes of a session (Linux /proc): the batch and its cluster's workers."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == session:
            found.append(int(stat.parent.name))
    return found


def _gone_soon(session: int) -> bool:
    deadline = time.monotonic() + 10
    while _in_session(session):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)
    return True


@pytest.mark.slow  # two local clusters, ~10 s on 2 cores
def test_bench_batch_reports_rates_efficiency_overhead_and_the_cohort_model(capsys):
    from touchframe.commands.bench.batch import MODEL

    assert main(["bench", "batch", "--subjects", "2", "--workers", "2,1", "--size", "64x48", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    one, two = report["runs"]
    assert (one["workers"], two["workers"]) == (1, 2) and one["efficiency"] == 1.0
    for run in report["runs"]:
        assert run["subjects"] == 2 and run["subjects_per_min"] > 0 and run["task_s_mean"] > 0
        assert run["noop_ms"] > 0 and run["startup_s"] > 0
    ratio = two["subjects_per_min"] / (2 * one["subjects_per_min"])
    assert two["efficiency"] == pytest.approx(ratio, abs=1e-3)
    model = report["model"]
    assert (model["subjects"], model["workers"], model["rounds"]) == (*MODEL, 20)
    expected = one["startup_s"] + MODEL[0] * one["noop_ms"] / 1e3 + 20 * model["task_s"]
    assert model["seconds"] == pytest.approx(expected, abs=0.1)
