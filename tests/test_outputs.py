"""Where results go: ``-o FILE`` and stdout, for every command that writes.

A regular file is replaced atomically; an existing device or FIFO is written in place and
stays what it is (as root, a rename over ``/dev/null`` would replace the system's); a
target that cannot be written, or a write that fails (a full device, a closed pipe), is
one line naming the file and exit 2, with no temporary file left behind.  The tests run
as root, which passes every permission check: the unwritable targets are under ``/proc``
and ``/sys``, or below a regular file."""

import errno
import json
import os
import stat
import subprocess
import threading
from pathlib import Path

import pytest
from conftest import EXAMPLES, TIMEOUT, cli_argv, run

from ompl_spc import InputError
from ompl_spc.app.files import atomic_path, check_output, write_json_records

SIMULATE, CORRECT, PLAN = (EXAMPLES / n for n in ("simulate.jsonl", "correct_car.json",
                                                  "plan_car_free.json"))
INPUTS = {"simulate": [SIMULATE], "correct": [CORRECT], "plan": [PLAN, "--time", "5", "-q"],
          "demo": ["car-correction"]}
RESULTS = ("simulate", "correct", "plan")  # the commands whose -o is a JSON result
HAS_DEV_FULL = Path("/dev/full").exists() and stat.S_ISCHR(os.stat("/dev/full").st_mode)


def one_line(code, err, *mentions):
    assert code == 2, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for word in mentions:
        assert word in err, (word, err)


def suffix(command):
    return ".png" if command == "demo" else ".json"


def unwritable(tmp_path, command):
    """Targets root cannot write either: /proc takes no files, /sys refuses them, and a
    regular file is no folder."""
    blocker = tmp_path / "file.txt"
    blocker.write_text("mine")
    targets = [Path(f"/proc/x{suffix(command)}"), blocker / f"r{suffix(command)}"]
    if Path("/sys").is_dir():
        targets.append(Path(f"/sys/x{suffix(command)}"))
    return targets


@pytest.mark.parametrize("command", INPUTS)
def test_an_unwritable_target_is_one_line_before_any_work(tmp_path, command):
    for target in unwritable(tmp_path, command):
        code, out, err = run(command, *INPUTS[command], "-o", target, cwd=tmp_path)
        one_line(code, err, "-o", str(target))
        assert out == "" and not target.exists()
    assert (tmp_path / "file.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]  # nothing else made


@pytest.mark.parametrize("command", RESULTS)
def test_dev_null_stays_a_character_device(command):
    before = os.stat("/dev/null")
    code, out, err = run(command, *INPUTS[command], "-o", "/dev/null")
    assert code in (0, 1) and "Traceback" not in err, err
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert after.st_ino == before.st_ino  # the same node, written in place
    assert out == ""


def read_fifo(path, into):
    with open(path, "rb") as fifo:
        into.append(fifo.read())


@pytest.mark.parametrize("command", ["simulate", "correct"])
def test_a_fifo_is_written_in_place(tmp_path, command):
    fifo = tmp_path / "results.json"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=read_fifo, args=(fifo, got), daemon=True)
    reader.start()
    code, out, err = run(command, *INPUTS[command], "-o", fifo)
    reader.join(timeout=60)
    assert code == 0, err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    text = got[0].decode()
    if command == "simulate":
        assert all("final_state" in json.loads(line) for line in text.splitlines())
    else:
        assert json.loads(text)["success"]
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]  # no temporary left


@pytest.mark.skipif(not HAS_DEV_FULL, reason="no /dev/full")
@pytest.mark.parametrize("command", RESULTS)
def test_output_onto_a_full_device_is_one_line(command):
    code, out, err = run(command, *INPUTS[command], "-o", "/dev/full")
    one_line(code, err, "-o", "/dev/full", "No space left on device")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


@pytest.mark.skipif(not HAS_DEV_FULL, reason="no /dev/full")
@pytest.mark.parametrize("command", INPUTS)
def test_stdout_onto_a_full_device_is_one_line(tmp_path, command):
    extra = ["-o", tmp_path / "figure.png"] if command == "demo" else []
    with open("/dev/full", "w") as full:
        proc = subprocess.run(cli_argv(command, *INPUTS[command], *extra), stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=TIMEOUT,
                              env={**os.environ, "MPLBACKEND": "Agg"})
    one_line(proc.returncode, proc.stderr, "stdout", "No space left on device")


def test_stdout_onto_a_closed_pipe_is_one_line():
    proc = subprocess.Popen(cli_argv("simulate", SIMULATE, "--step", "0.01"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # the reader went away (`| head`, a closed socket)
    err = proc.stderr.read()
    code = proc.wait(timeout=TIMEOUT)
    one_line(code, err, "stdout", "Broken pipe")


def test_a_write_that_fails_leaves_nothing_behind(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("the old result")
    with pytest.raises(InputError) as error:
        with atomic_path(target) as temporary:
            Path(temporary).write_text("half")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert error.value.field == "-o/--output"
    assert str(target) in error.value.reason and "No space left" in error.value.reason
    assert target.read_text() == "the old result"
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_results_replace_a_regular_file_atomically(tmp_path):
    target = tmp_path / "r.jsonl"
    target.write_text("old\n")
    inode = os.stat(target).st_ino
    write_json_records([{"a": 1}, {"b": 2}], True, target)
    assert target.read_text() == '{"a": 1}\n{"b": 2}\n'
    assert os.stat(target).st_ino != inode  # a new file renamed over the old one
    assert [p.name for p in tmp_path.iterdir()] == ["r.jsonl"]


def test_check_output_takes_a_fifo_and_refuses_what_root_cannot_write(tmp_path):
    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    assert check_output(fifo) == fifo
    assert [p.name for p in tmp_path.iterdir()] == ["f"]  # its folder is not touched
    for target in unwritable(tmp_path, "correct"):
        with pytest.raises(InputError, match="cannot"):
            check_output(target)

