#!/usr/bin/env bash
# kinegen as a user installs it: build the wheel, install it in a fresh venv outside
# the checkout (dependencies from the registry, pinned by constraints.txt), and run
# generate, build, ik and fk from another directory. Fails if any command fails or if
# the installed kinegen reads anything from the checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
work=$(mktemp -d /tmp/kinegen-wheel.XXXXXX)
trap 'rm -rf "$work"' EXIT

python3 -m pip wheel -q --no-deps -w "$work/dist" .
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install -q -c constraints.txt "$work"/dist/kinegen-*.whl
kg="$work/venv/bin/kinegen"

mkdir "$work/user" && cd "$work/user"
"$work/venv/bin/python" - "$repo" <<'PY'
import sys
from pathlib import Path

import kinegen
from kinegen import paths

repo = Path(sys.argv[1]).resolve()
for where in (Path(kinegen.__file__), paths.TEMPLATES, paths.DERIVATION, paths.GENERATED):
    assert repo not in where.resolve().parents, f"{where} is in the checkout {repo}"
    assert where.exists(), where
print("installed kinegen:", Path(kinegen.__file__).parent)
PY
"$kg" --version
"$kg" generate --quiet
test -f generated/paper_table1/c/paper_table1_kinematics.c
test -f generated/paper_table1/MANIFEST.json
"$kg" generate --quiet | grep -q "up to date"
cp "$repo/examples/asymmetric.toml" mine.toml
"$kg" generate --quiet --geometry mine.toml --backend c
test -f generated/asymmetric/c/asymmetric_kinematics.c
"$kg" ik --pose "10 -5 0.05 260 0.1 -0.05" > ik.json
q=$("$work/venv/bin/python" -c "import json; print(' '.join(map(repr, json.load(open('ik.json'))['actuators'])))")
"$kg" fk --actuators "$q" > fk.json
"$work/venv/bin/python" - <<'PY'
import json

pose = json.load(open("fk.json"))["pose"]
want = [10, -5, 0.05, 260, 0.1, -0.05]
assert max(abs(a - b) for a, b in zip(pose, want, strict=True)) < 1e-9, pose
print("ik -> fk from the wheel:", pose)
PY
"$kg" build --quiet --samples 200
test ! -e "$repo/generated/asymmetric"
echo "wheel: installed outside the checkout, generate/ik/fk/build passed"
