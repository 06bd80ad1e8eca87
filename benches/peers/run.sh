#!/bin/sh
# Runs dexl's solvers and the peers on the problem set, back to back, and prints
# the comparison (docs/performance.md). Not part of CI: it needs Python 3 and
# the network (or a pip cache) for the pinned peers.
set -eu
cd "$(dirname "$0")/../.."
venv=target/peers/venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q -r benches/peers/requirements.txt
fi
cargo bench --bench peers
"$venv/bin/python" benches/peers/peers.py target/peers/dexl.json
