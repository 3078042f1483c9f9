"""Copy EvoGym 2.0.0's task world files into voxelgym's data folder, unchanged in content.

Run it with the Python of an EvoGym 2.0.0 install (``../shared/evogym-ref/setup.sh`` makes
one at /tmp/evogym-ref-venv); it does not import EvoGym, only finds its package folder:

    /tmp/evogym-ref-venv/bin/python packages/voxelgym/tools/export_evogym_worlds.py

Every ``envs/sim_files/*.json`` is parsed and written back compactly (same objects in the
same order, same indices, types and neighbours), and ``SOURCES.json`` records the EvoGym
version and the SHA-256 of each original file, so a later export can be checked against it.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import importlib.util
import json
from pathlib import Path

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "src" / "voxelgym" / "worlds"


def sim_files() -> Path:
    spec = importlib.util.find_spec("evogym")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("evogym is not installed in this Python (use EvoGym's venv)")
    folder = Path(next(iter(spec.submodule_search_locations))) / "envs" / "sim_files"
    if not folder.is_dir():
        raise SystemExit(f"no sim_files folder at {folder}")
    return folder


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args()
    version = importlib.metadata.version("evogym")
    if version != "2.0.0":
        raise SystemExit(f"expected EvoGym 2.0.0, found {version}")
    args.out.mkdir(parents=True, exist_ok=True)
    sources = {}
    for path in sorted(sim_files().glob("*.json")):
        raw = path.read_bytes()
        data = json.loads(raw)
        (args.out / path.name).write_text(json.dumps(data, separators=(",", ":")) + "\n")
        sources[path.name] = hashlib.sha256(raw).hexdigest()
    manifest = {"evogym": version, "files": sources}
    (args.out / "SOURCES.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(sources)} world files to {args.out}")


if __name__ == "__main__":
    main()
