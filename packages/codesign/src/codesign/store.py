"""The run store: one SQLite database (WAL) per run folder, controller files beside it.

Tables hold the config, every body, every learning-curve point, every committed controller
(the file and the budget it was trained to), every schedule decision, the per-generation
fitness / A / alpha and survivor sets, evaluation episodes (return and actuation energy) and
re-evaluations. Training progress commits after each training segment; a generation's
decisions commit in one transaction. Controller files are written under a fresh name and only
referenced once the transaction that names them commits, so a kill at any moment leaves a
consistent store.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from collections.abc import Iterable, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from codesign.config import RunConfig
from codesign.errors import StoreError
from ppo_lite.stats import STAT_NAMES

FORMAT = "codesign-run/1"
DB_NAME = "run.sqlite"
CONTROLLERS = "controllers"
LOCK_NAME = ".lock"

PPO_STATS = STAT_NAMES  # ppo-lite's diagnostics, one REAL column each in ppo_stats

SCHEMA = """
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE bodies(
    id INTEGER PRIMARY KEY, hash TEXT NOT NULL UNIQUE, grid TEXT NOT NULL,
    parent_id INTEGER, generation INTEGER NOT NULL,
    voxels INTEGER NOT NULL, actuators INTEGER NOT NULL);
CREATE TABLE controllers(
    body_id INTEGER NOT NULL, kind TEXT NOT NULL, budget INTEGER NOT NULL, file TEXT NOT NULL,
    PRIMARY KEY(body_id, kind));
CREATE TABLE curve_points(
    body_id INTEGER NOT NULL, kind TEXT NOT NULL, iteration INTEGER NOT NULL, value REAL,
    PRIMARY KEY(body_id, kind, iteration));
CREATE TABLE episodes(
    body_id INTEGER NOT NULL, kind TEXT NOT NULL, budget INTEGER NOT NULL,
    episode_return REAL, energy REAL, steps INTEGER NOT NULL,
    PRIMARY KEY(body_id, kind, budget));
CREATE TABLE generations(
    generation INTEGER PRIMARY KEY, evaluations INTEGER NOT NULL,
    iterations_trained INTEGER NOT NULL, cumulative_iterations INTEGER NOT NULL,
    survivors TEXT NOT NULL);
CREATE TABLE pseudo_steps(
    generation INTEGER NOT NULL, step INTEGER NOT NULL, budget INTEGER NOT NULL, ratio REAL,
    mean_alpha_survivors REAL, mean_alpha_population REAL, survivors TEXT NOT NULL,
    PRIMARY KEY(generation, step));
CREATE TABLE evaluations(
    generation INTEGER NOT NULL, body_id INTEGER NOT NULL, budget INTEGER NOT NULL,
    fitness REAL, alpha REAL, potential REAL, status TEXT NOT NULL, survived INTEGER NOT NULL,
    PRIMARY KEY(generation, body_id));
CREATE TABLE reevaluations(
    body_id INTEGER PRIMARY KEY, iterations INTEGER NOT NULL, fitness REAL,
    potential REAL, alpha REAL, status TEXT NOT NULL);
CREATE TABLE ppo_stats(
    body_id INTEGER NOT NULL, kind TEXT NOT NULL, iteration INTEGER NOT NULL,
    {ppo_stat_columns}, PRIMARY KEY(body_id, kind, iteration));
CREATE TABLE llm_calls(
    call INTEGER PRIMARY KEY, generation INTEGER NOT NULL, messages TEXT NOT NULL,
    params TEXT NOT NULL, answer TEXT, error TEXT);
""".format(ppo_stat_columns=", ".join(f"{name} REAL" for name in PPO_STATS))
# Tables added after FORMAT was first written: a folder without them is opened and they are
# created (additive, nothing else changes).
ADDED_TABLES = ("llm_calls", "ppo_stats")  # created when an older run folder is opened


def _columns(conn: sqlite3.Connection) -> dict[str, list[str]]:
    tables = [r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")]
    return {t: [c[1] for c in conn.execute(f"PRAGMA table_info({t})")] for t in sorted(tables)}


def _temp_columns(conn: sqlite3.Connection, tables: Sequence[str]) -> dict[str, list[str]]:
    return {t: [c[1] for c in conn.execute(f"PRAGMA temp.table_info({t})")] for t in tables}


def _expected_columns() -> dict[str, list[str]]:
    conn = sqlite3.connect(":memory:")
    for stmt in SCHEMA.split(";"):
        if stmt.strip():
            conn.execute(stmt)
    cols = _columns(conn)
    conn.close()
    return cols


def _real(x: float | None) -> float | None:
    """NaN -> NULL (SQLite has no NaN); infinities are stored as such."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return None
    return float(x)


def _num(x: float | None) -> float:
    return math.nan if x is None else float(x)


@contextmanager
def _transaction(conn: sqlite3.Connection):
    """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK on any exception (autocommit connections)."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield conn
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    conn.execute("COMMIT")


def best_body(fitness: Mapping[int, float | None]) -> tuple[int, float] | None:
    """The body of highest fitness in ``fitness`` (body id -> fitness; ``None`` and NaN are
    no fitness), ties going to the lowest id, with its fitness; ``None`` when none has one.
    The one rule every command uses for "the best body"."""
    scored = {b: f for b, f in fitness.items() if f is not None and not math.isnan(f)}
    if not scored:
        return None
    body = max(scored, key=lambda b: (scored[b], -b))
    return body, scored[body]


def best_evaluation(evaluations: Iterable[dict]) -> dict | None:
    """The evaluation row (``body_id``, ``fitness``, ...) of :func:`best_body`, over every
    generation's rows: the highest fitness any body was selected with."""
    rows: dict[int, dict] = {}
    for row in evaluations:
        known = rows.get(row["body_id"])
        if row["fitness"] is not None and (known is None or row["fitness"] > known["fitness"]):
            rows[row["body_id"]] = row
    best = best_body({b: r["fitness"] for b, r in rows.items()})
    return rows[best[0]] if best else None


def check_free(folder: Path, marker: str, holds: str, resume: str) -> None:
    """Raise :class:`StoreError` unless ``folder`` is absent or empty; one holding ``marker``
    already holds a ``holds`` (a run, a study), which ``resume FOLDER`` continues."""
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        if (folder / marker).exists():
            raise StoreError(
                f"{folder} already holds a {holds}; continue it with `{resume} {folder}`"
            )
        raise StoreError(f"{folder} exists and is not empty; choose a new --out folder")


def folder_lock(folder: Path):
    """An exclusive lock on ``folder``, held while the returned file stays open (``None``
    where the OS has no ``fcntl``); ``OSError`` when another process holds it. The OS drops
    the lock when the process dies, kill -9 included."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no guard
        return None
    file = open(folder / LOCK_NAME, "w")  # noqa: SIM115 (held while open)
    try:
        fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        file.close()
        raise
    return file


def resume_controllers(conn: sqlite3.Connection) -> set[str]:
    """File names (under ``controllers/``) of the committed controllers that resuming the run
    may read: those a later training step can train on. A run controller is read again only
    while the run is unfinished, its body can still take part in a generation (it survived
    the last committed generation, or belongs to the generation in progress: no evaluation
    yet; searches never bring back a body they discarded, each keeps the hashes it has seen),
    and it stands below the most iterations the schedule trains a body to. A re-evaluation
    controller is read until its body's re-evaluation row is committed. Everything else is
    history: curves, episodes and fits are in the database."""
    meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
    keep: set[str] = set()
    if meta.get("finished") != "1":
        most = RunConfig.from_mapping(json.loads(meta["config"])).training_range()[1]
        last = conn.execute(
            "SELECT survivors FROM generations ORDER BY generation DESC LIMIT 1"
        ).fetchone()
        survivors = set(json.loads(last[0])) if last else set()
        evaluated = {b for (b,) in conn.execute("SELECT DISTINCT body_id FROM evaluations")}
        rows = conn.execute("SELECT body_id, budget, file FROM controllers WHERE kind = 'run'")
        keep |= {f for b, budget, f in rows
                 if budget < most and (b in survivors or b not in evaluated)}  # fmt: skip
    done = {b for (b,) in conn.execute("SELECT body_id FROM reevaluations")}
    rows = conn.execute("SELECT body_id, file FROM controllers WHERE kind = 'reeval'")
    keep |= {f for b, f in rows if b not in done}
    return keep


class RunStore:
    """Read and write one run folder. Create with :meth:`create`, open with :meth:`open`."""

    def __init__(self, folder: Path, conn: sqlite3.Connection, config: RunConfig) -> None:
        self.folder, self.conn, self.config = folder, conn, config

    # ------------------------------------------------------------------ open / create
    @staticmethod
    def _connect(path: Path) -> sqlite3.Connection:
        conn = sqlite3.connect(path, isolation_level=None, timeout=30)
        conn.execute("PRAGMA journal_mode=WAL")
        conn.execute("PRAGMA synchronous=NORMAL")
        conn.execute("PRAGMA foreign_keys=ON")
        return conn

    @staticmethod
    def _connect_readonly(path: Path) -> sqlite3.Connection:
        """A connection that never writes the database or its folder. A WAL database in a
        folder nobody may write (a shared results disk, an archive) has no ``-shm`` file to
        coordinate readers through; with nothing writing there it is read as immutable."""
        uri = f"file:{path.resolve()}?mode=ro"
        try:
            conn = sqlite3.connect(uri, uri=True, isolation_level=None, timeout=30)
            conn.execute("SELECT count(*) FROM sqlite_master").fetchone()
        except sqlite3.OperationalError:
            conn = sqlite3.connect(uri + "&immutable=1", uri=True, isolation_level=None)
        return conn

    @staticmethod
    def check_new(folder: str | Path) -> None:
        """Raise :class:`StoreError` unless ``folder`` is free for a new run (absent or empty)."""
        check_free(Path(folder), DB_NAME, "run", "codesign resume")

    @classmethod
    def create(cls, folder: str | Path, config: RunConfig, version: str) -> RunStore:
        """A new run folder; refuses a folder that already holds anything."""
        from codesign.tasks import fingerprint_text

        folder = Path(folder)
        cls.check_new(folder)
        (folder / CONTROLLERS).mkdir(parents=True, exist_ok=True)
        conn = cls._connect(folder / DB_NAME)
        with _transaction(conn):
            for stmt in SCHEMA.split(";"):
                if stmt.strip():
                    conn.execute(stmt)
            conn.executemany(
                "INSERT INTO meta VALUES (?, ?)",
                [
                    ("format", FORMAT),
                    ("codesign_version", version),
                    ("config", config.to_json()),
                    ("finished", "0"),
                    ("task_fingerprint", fingerprint_text(config.task)),
                ],
            )
        return cls(folder, conn, config)

    @staticmethod
    def check_writable(folder: str | Path) -> None:
        """Raise :class:`StoreError` when the run folder or its database may not be written
        (commands that train or re-evaluate need both)."""
        folder = Path(folder)
        db = folder / DB_NAME
        if (
            folder.is_dir()
            and db.is_file()
            and not (os.access(folder, os.W_OK) and os.access(db, os.W_OK))
        ):
            raise StoreError(
                f"{folder} is read-only; this command writes to the run (copy the folder, or "
                "unpack its pack, somewhere you may write)"
            )

    @classmethod
    def open(cls, folder: str | Path, readonly: bool = False) -> RunStore:
        """An existing run folder; clear errors for a missing, corrupt or foreign database.
        ``readonly`` (every reader: show, export, report, render) never writes to the folder,
        so read-only folders are read normally; writers say so when they lack write access."""
        folder = Path(folder)
        db = folder / DB_NAME
        if not folder.is_dir():
            raise StoreError(f"{folder} is not a run folder (it does not exist)")
        if not db.is_file():
            raise StoreError(f"{folder} is not a run folder (no {DB_NAME} in it)")
        if not readonly:
            cls.check_writable(folder)
        try:
            conn = cls._connect_readonly(db) if readonly else cls._connect(db)
            rows = dict(conn.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{db} is not a readable codesign database ({exc})") from None
        if rows.get("format") != FORMAT:
            conn.close()
            raise StoreError(f"{db} is not a codesign run (format {rows.get('format')!r})")
        found, expected = _columns(conn), _expected_columns()
        missing = sorted(set(expected) - set(found))
        if missing and set(missing) <= set(ADDED_TABLES):
            added = [stmt for stmt in SCHEMA.split(";")
                     if any(f"CREATE TABLE {name}(" in stmt for name in missing)]  # fmt: skip
            if readonly:  # a reader sees them empty, in this connection's memory only
                for stmt in added:
                    conn.execute(stmt.replace("CREATE TABLE", "CREATE TEMP TABLE", 1))
                found = {**found, **_temp_columns(conn, missing)}
            else:
                with _transaction(conn):
                    for stmt in added:
                        conn.execute(stmt)
                found = _columns(conn)
        if any(found.get(table) != columns for table, columns in expected.items()):
            # tables a newer version added are left alone; a changed or missing one is not
            conn.close()
            raise StoreError(
                f"{db} was written by another codesign version (its tables differ from "
                f"{FORMAT}'s); open it with that version"
            )
        try:
            config = RunConfig.from_mapping(json.loads(rows["config"])).validate()
        except (KeyError, ValueError) as exc:
            conn.close()
            raise StoreError(f"{db} holds an unreadable run config ({exc})") from None
        if not readonly:
            (folder / CONTROLLERS).mkdir(exist_ok=True)
        return cls(folder, conn, config)

    def check_controllers(self) -> None:
        """Raise :class:`StoreError` naming the first controller file that resuming will read
        (:func:`resume_controllers`) and that is missing or does not load."""
        from codesign.training import _load

        for name in sorted(resume_controllers(self.conn)):
            path = self.folder / CONTROLLERS / name
            if not path.is_file():
                raise StoreError(
                    f"{path} is missing, and resuming needs it; restore the folder from a "
                    "copy or a pack"
                )
            try:
                _load(path.read_bytes())
            except Exception as exc:  # torch's unpickling: any error means a damaged file
                raise StoreError(
                    f"{path} is damaged ({type(exc).__name__}); restore the folder from a "
                    "copy or a pack"
                ) from None

    def lock(self) -> None:
        """Take the folder for writing: a second ``run``/``resume``/``reevaluate`` on the same
        folder stops with a clear error. The OS drops the lock when the process dies (kill -9
        included), so a killed run can be resumed at once."""
        try:
            self._lock = folder_lock(self.folder)
        except OSError:
            self.conn.close()
            raise StoreError(
                f"{self.folder} is in use by another codesign process (run, resume or "
                "reevaluate); wait for it or stop it first"
            ) from None

    def close(self) -> None:
        self.conn.close()
        lock = getattr(self, "_lock", None)
        if lock is not None:
            lock.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def meta(self, key: str) -> str | None:
        row = self.conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return row[0] if row else None

    def set_meta(self, key: str, value: str) -> None:
        with _transaction(self.conn):
            self.conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    # ------------------------------------------------------------------ bodies
    def add_bodies(self, members: Iterable) -> None:
        """Record morph-evolve members (idempotent); a different body under a known id is an
        inconsistency (the folder was written by another seed or code version)."""
        with _transaction(self.conn):
            for m in members:
                row = self.conn.execute("SELECT hash FROM bodies WHERE id = ?", (m.id,)).fetchone()
                if row is not None:
                    if row[0] != m.hash:
                        raise StoreError(
                            f"body {m.id} in {self.folder} is {row[0]}, but this run produces "
                            f"{m.hash}: the folder was written by another version or config"
                        )
                    continue
                body = np.asarray(m.body)
                self.conn.execute(
                    "INSERT INTO bodies VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (
                        m.id,
                        m.hash,
                        json.dumps(body.tolist()),
                        m.parent_id,
                        m.generation,
                        int((body > 0).sum()),
                        int(np.isin(body, (3, 4)).sum()),
                    ),
                )

    def bodies(self) -> dict[int, dict]:
        rows = self.conn.execute(
            "SELECT id, hash, grid, parent_id, generation, voxels, actuators FROM bodies "
            "ORDER BY id"
        )
        return {
            r[0]: {
                "id": r[0],
                "hash": r[1],
                "grid": np.array(json.loads(r[2]), dtype=np.int64),
                "parent_id": r[3],
                "generation": r[4],
                "voxels": r[5],
                "actuators": r[6],
            }
            for r in rows
        }

    # ------------------------------------------------------------------ training progress
    def controller_path(self, body_id: int, kind: str, budget: int) -> Path:
        return self.folder / CONTROLLERS / f"{kind}-{body_id}-{budget}.pt"

    def controllers(self, kind: str) -> dict[int, tuple[int, Path]]:
        """body id -> (budget trained to, controller file) of committed controllers."""
        rows = self.conn.execute(
            "SELECT body_id, budget, file FROM controllers WHERE kind = ?", (kind,)
        )
        return {b: (budget, self.folder / CONTROLLERS / f) for b, budget, f in rows}

    def curves(self, kind: str) -> dict[int, list[tuple[int, float]]]:
        out: dict[int, list[tuple[int, float]]] = {}
        rows = self.conn.execute(
            "SELECT body_id, iteration, value FROM curve_points WHERE kind = ? "
            "ORDER BY body_id, iteration",
            (kind,),
        )
        for b, it, v in rows:
            out.setdefault(b, []).append((it, _num(v)))
        return out

    def ppo_stats(self, kind: str) -> list[dict]:
        """PPO's training diagnostics per body and iteration (ppo-lite's STAT_NAMES)."""
        rows = self.conn.execute(
            f"SELECT body_id, iteration, {', '.join(PPO_STATS)} FROM ppo_stats WHERE kind = ? "
            "ORDER BY body_id, iteration",
            (kind,),
        )
        names = ("body_id", "iteration", *PPO_STATS)
        return [{n: (_num(v) if n in PPO_STATS else v) for n, v in zip(names, r, strict=True)}
                for r in rows]  # fmt: skip

    def commit_training(self, kind: str, results: Sequence[dict]) -> None:
        """One training segment: new controller files (already written), their budgets, the
        new curve points and the evaluation episodes, in one transaction; old files go after."""
        old = self.controllers(kind)
        with _transaction(self.conn):
            for r in results:
                b = r["body_id"]
                self.conn.execute(
                    "INSERT OR REPLACE INTO controllers VALUES (?, ?, ?, ?)",
                    (b, kind, r["budget"], r["file"].name),
                )
                self.conn.executemany(
                    "INSERT OR REPLACE INTO curve_points VALUES (?, ?, ?, ?)",
                    [(b, kind, int(it), _real(v)) for it, v in r["curve"]],
                )
                self.conn.executemany(
                    "INSERT OR REPLACE INTO ppo_stats VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    [(b, kind, int(row["iteration"]), *(_real(row[n]) for n in PPO_STATS))
                     for row in r.get("stats", ())],
                )  # fmt: skip
                ep = r["episode"]
                self.conn.execute(
                    "INSERT OR REPLACE INTO episodes VALUES (?, ?, ?, ?, ?, ?)",
                    (b, kind, r["budget"], _real(ep["return"]), _real(ep["energy"]), ep["steps"]),
                )
        for r in results:
            prev = old.get(r["body_id"])
            if prev is not None and prev[1] != r["file"]:
                prev[1].unlink(missing_ok=True)

    def remove_orphan_files(self) -> int:
        """Delete controller files no committed row names (left by a killed segment)."""
        named = {f for (f,) in self.conn.execute("SELECT file FROM controllers").fetchall()}
        removed = 0
        for path in (self.folder / CONTROLLERS).glob("*"):
            if path.name not in named:
                path.unlink(missing_ok=True)
                removed += 1
        return removed

    # ------------------------------------------------------------------ generations
    def generations(self) -> dict[int, dict]:
        rows = self.conn.execute(
            "SELECT generation, evaluations, iterations_trained, cumulative_iterations, "
            "survivors FROM generations ORDER BY generation"
        )
        return {
            g: {
                "generation": g,
                "evaluations": e,
                "iterations_trained": it,
                "cumulative_iterations": cum,
                "survivors": tuple(json.loads(s)),
            }
            for g, e, it, cum, s in rows
        }

    def commit_generation(
        self,
        generation: int,
        record,
        members: Sequence[int],
        evaluations: int,
        cumulative_iterations: int,
    ) -> None:
        """A schedule's GenerationRecord for ``members`` (ids), in one transaction."""
        survivors = set(record.survivors)
        with _transaction(self.conn):
            self.conn.execute(
                "INSERT INTO generations VALUES (?, ?, ?, ?, ?)",
                (
                    generation,
                    evaluations,
                    record.iterations_trained,
                    cumulative_iterations,
                    json.dumps([int(s) for s in record.survivors]),
                ),
            )
            for step, p in enumerate(record.steps):
                self.conn.execute(
                    "INSERT INTO pseudo_steps VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (
                        generation,
                        step,
                        p.budget,
                        _real(p.ratio),
                        _real(p.mean_alpha_survivors),
                        _real(p.mean_alpha_population),
                        json.dumps([int(s) for s in p.survivors]),
                    ),
                )
            for m in members:
                self.conn.execute(
                    "INSERT INTO evaluations VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        generation,
                        int(m),
                        int(record.budgets[m]),
                        _real(record.fitness[m]),
                        _real(record.alpha[m]),
                        _real(record.potential[m]),
                        str(record.status[m]),
                        int(m in survivors),
                    ),
                )

    def evaluations(self) -> list[dict]:
        rows = self.conn.execute(
            "SELECT generation, body_id, budget, fitness, alpha, potential, status, survived "
            "FROM evaluations ORDER BY generation, body_id"
        )
        return [
            {
                "generation": g,
                "body_id": b,
                "budget": c,
                "fitness": _num(f),
                "alpha": _num(a),
                "potential": _num(p),
                "status": st,
                "survived": bool(s),
            }
            for g, b, c, f, a, p, st, s in rows
        ]

    def pseudo_steps(self) -> list[dict]:
        rows = self.conn.execute(
            "SELECT generation, step, budget, ratio, mean_alpha_survivors, "
            "mean_alpha_population, survivors FROM pseudo_steps ORDER BY generation, step"
        )
        return [
            {
                "generation": g,
                "step": s,
                "budget": c,
                "ratio": _num(r),
                "mean_alpha_survivors": _num(ms),
                "mean_alpha_population": _num(mp),
                "survivors": tuple(json.loads(sv)),
            }
            for g, s, c, r, ms, mp, sv in rows
        ]

    def episodes(self, kind: str = "run") -> list[dict]:
        rows = self.conn.execute(
            "SELECT body_id, budget, episode_return, energy, steps FROM episodes "
            "WHERE kind = ? ORDER BY body_id, budget",
            (kind,),
        )
        return [
            {"body_id": b, "budget": c, "episode_return": _num(r), "energy": _num(e), "steps": s}
            for b, c, r, e, s in rows
        ]

    # ------------------------------------------------------------------ re-evaluation
    def commit_reevaluations(self, rows: Sequence[dict]) -> None:
        with _transaction(self.conn):
            for r in rows:
                self.conn.execute(
                    "INSERT OR REPLACE INTO reevaluations VALUES (?, ?, ?, ?, ?, ?)",
                    (
                        r["body_id"],
                        r["iterations"],
                        _real(r["fitness"]),
                        _real(r["potential"]),
                        _real(r["alpha"]),
                        r["status"],
                    ),
                )

    # ------------------------------------------------------------------ chat-model calls
    def llm_call(self, call: int) -> dict | None:
        """The stored chat-model call number ``call`` (LASeR's transcript), if any."""
        row = self.conn.execute(
            "SELECT generation, messages, params, answer, error FROM llm_calls WHERE call = ?",
            (call,),
        ).fetchone()
        if row is None:
            return None
        return {"generation": row[0], "messages": json.loads(row[1]),
                "params": json.loads(row[2]), "answer": row[3], "error": row[4]}  # fmt: skip

    def add_llm_call(self, call: int, generation: int, messages, params, answer, error) -> None:
        """Record one chat-model call and its answer (or its error) at once."""
        with _transaction(self.conn):
            self.conn.execute(
                "INSERT INTO llm_calls VALUES (?, ?, ?, ?, ?, ?)",
                (call, generation, json.dumps(messages), json.dumps(params, sort_keys=True),
                 answer, error),
            )  # fmt: skip

    def llm_calls(self) -> list[dict]:
        rows = self.conn.execute(
            "SELECT call, generation, messages, params, answer, error FROM llm_calls ORDER BY call"
        )
        return [{"call": r[0], "generation": r[1], "messages": r[2], "params": r[3],
                 "answer": r[4], "error": r[5]} for r in rows]  # fmt: skip

    def reevaluations(self) -> dict[int, dict]:
        rows = self.conn.execute(
            "SELECT body_id, iterations, fitness, potential, alpha, status FROM reevaluations"
        )
        return {
            b: {
                "body_id": b,
                "iterations": it,
                "fitness": _num(f),
                "potential": _num(p),
                "alpha": _num(a),
                "status": s,
            }
            for b, it, f, p, a, s in rows
        }
