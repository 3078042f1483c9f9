"""``codesign run --search laser`` against a real local chat server with scripted answers:
the transcript in the run store, no secret on disk, kill -9 and a resume that asks the model
only for what was not stored, and the clear line for an unreachable model."""

import os
import signal
import sqlite3
import subprocess
import time

import numpy as np
import pytest
from helpers import TINY, codesign, command, exports

import morph_evolve as me
from morph_laser.testing import ChatServer

SECRET = "sk-test-never-on-disk"
# population 3 with 2 survivors: one new body a generation, so LASeR's model proposes from
# generation 5 on (4 warm-up generations of mutants)
ARGS = [*TINY, "--budget", "9", "--schedule", "fixed:4", "--search", "laser",
        "--llm-model", "scripted", "--seed", "2", "--workers", "1"]  # fmt: skip


def script(n=40):
    rng = np.random.default_rng(12)
    out = [("answer", "Let me think... no."), ("status", 500)]
    seen = set()
    while len(out) < n:
        body = me.sample_body((5, 5), rng)
        if me.body_hash(body) not in seen:
            seen.add(me.body_hash(body))
            out.append(("answer", f"Here you go <begin>{body.tolist()}<end>"))
    return out


@pytest.fixture
def env(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    return {**os.environ, "OPENAI_API_KEY": SECRET}


def rows(db, sql):
    with sqlite3.connect(db) as conn:
        return conn.execute(sql).fetchall()


def test_a_laser_run_records_every_call_and_keeps_the_key_off_disk(tmp_path, env):
    folder = tmp_path / "run"
    with ChatServer(script()) as server:
        out = subprocess.run(
            [*command(), "run", *ARGS, "--llm-url", server.url, "--out", str(folder), "--quiet"],
            capture_output=True, text=True, env=env, timeout=900, check=True,
        )  # fmt: skip
        asked = len(server.requests)
    db = folder / "run.sqlite"
    calls = rows(db, "SELECT call, generation, answer, error FROM llm_calls ORDER BY call")
    assert len(calls) == asked - 1 > 0  # one HTTP request was the scripted 500, retried
    assert [c[0] for c in calls] == list(range(len(calls)))
    assert all(c[1] >= 5 for c in calls)  # the warm-up generations asked nothing
    assert calls[0][2] == "Let me think... no."  # stored as answered, counted as unparsable
    assert calls[1][2].startswith("Here you go")  # the HTTP 500 was retried by the client
    from_model = rows(
        db, "SELECT COUNT(*) FROM bodies WHERE parent_id IS NULL AND generation >= 5"
    )
    assert from_model[0][0] >= 1
    for path in folder.rglob("*"):
        if path.is_file():
            assert SECRET.encode() not in path.read_bytes(), path
    assert SECRET not in out.stdout + out.stderr
    assert "Here you go" in codesign("export", str(folder), "--table", "llm").stdout


def _wait_for(proc, needle):
    for line in proc.stderr:
        if needle in line:
            return
    raise AssertionError("the run ended before the kill point")


def test_kill_9_then_resume_asks_the_model_only_for_calls_not_stored(tmp_path, env):
    answers = script()
    whole = tmp_path / "whole"
    with ChatServer(answers) as server:
        subprocess.run(
            [*command(), "run", *ARGS, "--llm-url", server.url, "--out", str(whole), "--quiet"],
            env=env, timeout=900, check=True, capture_output=True,
        )  # fmt: skip
    folder = tmp_path / "killed"
    with ChatServer(answers) as server:
        proc = subprocess.Popen(
            [*command(), "run", *ARGS, "--llm-url", server.url, "--out", str(folder),
             "--log", "plain"],
            env=env, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
        )  # fmt: skip
        with proc:
            _wait_for(proc, "generation 5:")  # model calls stored, later ones to come
            time.sleep(0.3)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        url = server.url
    stored = rows(folder / "run.sqlite", "SELECT COUNT(*) FROM llm_calls")[0][0]
    assert stored > 0
    # resume with nothing listening at the stored URL: one line, nothing changed
    resumed = codesign("resume", str(folder), "--workers", "1", "--quiet", check=False)
    assert resumed.returncode == 1
    assert "no chat endpoint answers at" in resumed.stderr
    assert len(resumed.stderr.strip().splitlines()) == 1
    # the model, asked again at that address, continues the script where the stored
    # transcript ends: every stored call is answered from the store
    port = int(url.split("//")[1].split("/")[0].split(":")[1])
    with ChatServer(answers[stored:], port=port) as server:
        codesign("resume", str(folder), "--workers", "1", "--quiet")
        asked_again = len(server.requests)
    total = rows(whole / "run.sqlite", "SELECT COUNT(*) FROM llm_calls")[0][0]
    assert asked_again == total - stored
    assert exports(folder) == exports(whole)


def test_laser_needs_a_model_that_answers(tmp_path):
    out = codesign("run", *ARGS, "--out", str(tmp_path / "a"), check=False)
    assert out.returncode == 1
    assert "needs --llm-url" in out.stderr
    with ChatServer() as server:
        url = server.url  # closed when the block ends: nothing listens there any more
    out = codesign("run", *ARGS, "--llm-url", url, "--out", str(tmp_path / "b"), check=False)
    assert out.returncode == 1
    assert "no chat endpoint answers at" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "b").exists()
