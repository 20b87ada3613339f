#!/usr/bin/env bash
# mypy over the product packages (ftcbed, ftcbed.fdm, ftcbed.controller). setuptools maps the
# top-level fdm/ and controller/ into the ftcbed namespace (package-dir); mypy does not see the
# editable install's import hook, so this builds that namespace as a tree of symlinks in
# build/typecheck and maps the paths in mypy's output back to the real files.
# Settings: [tool.mypy] in pyproject.toml.
set -euo pipefail
cd "$(dirname "$0")/.."
top=$PWD
MYPY=$(realpath "${MYPY:-$top/.venv/bin/mypy}")
root=build/typecheck
rm -rf "$root/ftcbed"            # the tree only: mypy's cache (build/typecheck/.mypy_cache) stays
mkdir -p "$root/ftcbed"
for entry in ftcbed/*; do
    case "$entry" in *__pycache__) continue ;; esac
    ln -s "$top/$entry" "$root/ftcbed/"
done
ln -s "$top/fdm" "$root/ftcbed/fdm"
ln -s "$top/controller" "$root/ftcbed/controller"
status=0
out=$(cd "$root" && "$MYPY" --config-file "$top/pyproject.toml" -p ftcbed 2>&1) || status=$?
# ftcbed/fdm/x.py -> fdm/x.py, ftcbed/controller/x.py -> controller/x.py
printf '%s\n' "$out" | sed -E 's,^ftcbed/(fdm|controller)/,\1/,'
exit $status
