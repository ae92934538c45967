#!/usr/bin/env bash
# The tree follows its .clang-format (clang-format --dry-run finds nothing to change) and no
# line of C or C++ is longer than 120 columns; the check finds a planted breach of each.
source "$(dirname "$0")/common.bash"
w=$(workdir style)
cd "$here" || exit 1
mapfile -t files < <(git ls-files lib plant controller teleop tools tests | grep -E '\.(c|h|cc|hh)$')
long=$(awk 'length > 120 { print FILENAME ":" FNR }' "${files[@]}")
[ -n "$long" ] && echo "$long" | head -5 | sed 's/^/# over 120: /'
check "no line over 120 columns in ${#files[@]} files" test -z "$long"
if ! command -v clang-format > /dev/null; then
  skip "the tree follows .clang-format" "clang-format not installed (scripts/install-deps.sh installs it)"
  finish
fi
clang-format --dry-run --Werror "${files[@]}" > "$w/format.out" 2>&1; rc=$?
grep -m 3 'error:' "$w/format.out" | sed 's/^/# /'
check "the tree follows .clang-format (exit $rc)" test $rc = 0
# a planted breach: a misindented line and one over 120 columns, in a copy with the tree's style
cp .clang-format "$w/"
printf 'int f(void)\n{\n      return 1;\n}\nint g_%0120d;\n' 0 > "$w/bad.c"
clang-format --dry-run --Werror "$w/bad.c" > /dev/null 2>&1; rc=$?
check "a misindented line is found (exit $rc)" test $rc != 0
check "a line over 120 columns is found" test -n "$(awk 'length > 120' "$w/bad.c")"
finish
