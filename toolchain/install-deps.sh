#!/usr/bin/env bash
# Installs the Debian packages a kind of build needs, as listed in toolchain/debian-packages.txt.
#
#   toolchain/install-deps.sh [KIND...]     KIND: build vision test bench fuzz format, the cross
#                                           targets nao-v5 nao-v6 aarch64, or all
#                                           (default: build vision test)
#
# Idempotent: packages already installed are left alone, and when nothing is missing it prints
# nothing and does not touch apt. Needs root for apt-get (re-runs itself with sudo if present).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
list="$here/debian-packages.txt"

kinds=("$@")
[ ${#kinds[@]} -gt 0 ] || kinds=(build vision test)
if [ "${kinds[0]}" = "-h" ] || [ "${kinds[0]}" = "--help" ]; then
  sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  exit 0
fi

known=$(sed -n 's/^\([a-z0-9-]*\):.*/\1/p' "$list")
wanted=()
for kind in "${kinds[@]}"; do
  if [ "$kind" = all ]; then
    # shellcheck disable=SC2206
    wanted+=($known)
  elif grep -qx "$kind" <<<"$known"; then
    wanted+=("$kind")
  else
    echo "install-deps.sh: unknown kind '$kind' (known: all $(echo $known))" >&2
    exit 2
  fi
done

packages=()
for kind in "${wanted[@]}"; do
  # shellcheck disable=SC2207
  packages+=($(sed -n "s/^$kind:[[:space:]]*//p" "$list"))
done

missing=()
for p in "${packages[@]}"; do
  # One status line per installed architecture of the package (Debian multiarch).
  dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -qx "install ok installed" ||
    missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then
    exec sudo "${BASH_SOURCE[0]}" "${kinds[@]}"
  fi
  echo "install-deps.sh: missing packages (${missing[*]}) and not root; run as root" >&2
  exit 1
fi

echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# A target's packages ("name:arch") need its dpkg architecture.
native=$(dpkg --print-architecture)
for p in "${missing[@]}"; do
  case "$p" in
    *:*)
      arch=${p##*:}
      if [ "$arch" != "$native" ] && ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
        dpkg --add-architecture "$arch"
      fi
      ;;
  esac
done
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
