#!/usr/bin/env bash
# The package as a user installs it: build the wheel from this checkout, install it into a
# fresh venv outside the checkout, and there
#   1. fly the packaged paper-calm on JSBSim by its bare name: the record's columns are
#      the checkout's, bit for bit (validation/record_digests.py's column digests);
#   2. `import fdm` and `import controller` fail (one namespace, ftcbed);
#   3. a plug-in law in a file named controller.py beside its scenario flies;
#   4. the benchmark's packaged suite loads (ftcbed benchmark show).
# Usage: .ci/check_wheel.sh  (from anywhere; uses .venv of the checkout for the reference)
set -euo pipefail
cd "$(dirname "$0")/.."
CHECKOUT=$PWD
PY=${PYTHON:-python3}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/ftcbed-wheel.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
say() { echo "check_wheel: $*"; }
quiet() {  # run a pip step; its output only when it fails
    "$@" >"$TMP/pip.log" 2>&1 || { cat "$TMP/pip.log" >&2; exit 1; }
}

say "building the wheel"
# from a copy of the sources (tracked and new files, as a clone has them): no build/ or
# egg-info left over from an earlier build can slip into the wheel
mkdir "$TMP/src"
git ls-files -z --cached --others --exclude-standard | tar --null --ignore-failed-read -T - -cf - 2>/dev/null | tar -xf - -C "$TMP/src"
quiet .venv/bin/python -m pip wheel --quiet --no-deps --wheel-dir "$TMP/dist" "$TMP/src"
WHEEL=$(ls "$TMP"/dist/ftcbed-*.whl)
say "$(basename "$WHEEL"): $(.venv/bin/python -c "import zipfile,sys; n=zipfile.ZipFile(sys.argv[1]).namelist(); print(sum(f.endswith('.xml') for f in n), 'aircraft XML files,', sum(f.endswith('.yaml') for f in n), 'scenarios; top-level:', ' '.join(sorted({f.split('/')[0] for f in n if not f.split('/')[0].endswith(('.dist-info','.data'))})))" "$WHEEL")"

say "installing it into a fresh venv in $TMP"
"$PY" -m venv "$TMP/venv"
quiet "$TMP/venv/bin/python" -m pip install --quiet --upgrade pip
quiet "$TMP/venv/bin/python" -m pip install --quiet "$WHEEL"
mkdir -p "$TMP/work"
cd "$TMP/work"                      # outside the checkout: nothing of it on the path

say "1. paper-calm on JSBSim from the wheel, and from the checkout"
"$TMP/venv/bin/ftcbed" run paper-calm --plant jsbsim --out wheel-calm --no-figures >/dev/null
(cd "$CHECKOUT" && .venv/bin/ftcbed run scenarios/paper-calm.yaml --plant jsbsim \
    --out "$TMP/checkout-calm" --no-figures >/dev/null)
"$CHECKOUT/.venv/bin/python" - "$CHECKOUT" wheel-calm/record.npz "$TMP/checkout-calm/record.npz" <<'PYEOF'
import sys
sys.path.insert(0, sys.argv[1] + "/validation")
from record_digests import record_digests
a, b = record_digests(sys.argv[2]), record_digests(sys.argv[3])
diff = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
if diff:
    sys.exit(f"check_wheel: the wheel's paper-calm record differs from the checkout's in "
             f"{len(diff)} of {len(a)} columns: {', '.join(diff[:8])}")
print(f"check_wheel:    same record: {len(a)} columns, every column digest equal")
PYEOF

say "2. no top-level fdm or controller"
for mod in fdm controller; do
    if "$TMP/venv/bin/python" -c "import $mod" 2>/dev/null; then
        echo "check_wheel: 'import $mod' works in the wheel's venv: it must not" >&2
        exit 1
    fi
done
"$TMP/venv/bin/python" -c "import ftcbed.fdm, ftcbed.controller" 
say "   import fdm / import controller fail; ftcbed.fdm, ftcbed.controller import"

say "3. a plug-in in a file named controller.py"
mkdir mylaw
cp "$CHECKOUT/examples/pitch_pi.py" mylaw/controller.py
sed 's/"pitch_pi:PitchPI"/"controller:PitchPI"/' "$CHECKOUT/examples/pitch-pi.yaml" > mylaw/pi.yaml
grep -q '"controller:PitchPI"' mylaw/pi.yaml
"$TMP/venv/bin/ftcbed" run mylaw/pi.yaml --plant ideal --out pi --no-figures >/dev/null
"$TMP/venv/bin/python" -c "
import ftcbed
m = ftcbed.load('pi/record.npz').meta
assert m.controller == 'controller:PitchPI' and m.exit_status == 'completed', (m.controller, m.exit_status)
print('check_wheel:    controller:PitchPI flew', m.duration_s, 's:', m.exit_status)"

say "4. the FTC benchmark's packaged suite loads (its file matches its locked sha256)"
"$TMP/venv/bin/ftcbed" benchmark show ftc-uav-v1 | head -1
say "ok"
