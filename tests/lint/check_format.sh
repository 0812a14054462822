#!/usr/bin/env bash
# Every C++ source of the project is formatted as .clang-format says (clang-format 14).
# Usage: check_format.sh SOURCE_DIR
set -u
cd "$1" || exit 2
mapfile -t files < <(find engine rt io bench tests -name '*.h' -o -name '*.cpp' | sort)
if clang-format --dry-run --Werror "${files[@]}"; then
  echo "clang-format: ${#files[@]} files formatted as .clang-format says"
else
  echo "clang-format: files above differ from .clang-format (run clang-format -i on them)"
  exit 1
fi
