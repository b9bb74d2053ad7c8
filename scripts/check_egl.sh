#!/usr/bin/env bash
# Exits 0 if the dynamic linker can find every library named (default: libEGL.so.1 of libegl1
# and libEGL_mesa.so.0 of libegl-mesa0, what MUJOCO_GL=egl loads), 1 naming those it cannot.
#   bash scripts/check_egl.sh [LIBRARY ...]
# ldconfig is in /sbin or /usr/sbin, which a user's PATH (/usr/bin:/bin) may lack: it is called
# by its path. Without a linker cache, the standard library folders are looked in.
set -euo pipefail
(($# > 0)) || set -- libEGL.so.1 libEGL_mesa.so.0

cache=""
for ldconfig in "$(command -v ldconfig || true)" /sbin/ldconfig /usr/sbin/ldconfig; do
  if [[ -x "$ldconfig" ]]; then
    cache="$("$ldconfig" -p 2>/dev/null || true)"  # captured: a pipe into grep -q can SIGPIPE
    break
  fi
done

found() {
  [[ "$cache" == *$'\t'"$1 ("* ]] && return 0  # ldconfig -p: "<TAB>NAME (libc6,...) => PATH"
  local dir dirs
  IFS=: read -r -a dirs <<<"${LD_LIBRARY_PATH:-}"
  for dir in "${dirs[@]}" /usr/lib/*-linux-gnu /lib/*-linux-gnu /usr/lib64 /lib64 /usr/lib /lib; do
    [[ -n "$dir" && -e "$dir/$1" ]] && return 0
  done
  return 1
}

missing=()
for library in "$@"; do
  found "$library" || missing+=("$library")
done
if ((${#missing[@]} > 0)); then
  echo "not found: ${missing[*]}" >&2
  exit 1
fi
