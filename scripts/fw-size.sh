#!/usr/bin/env bash
# Builds the firmware crates/fw (one f32 DTNC drive-controller step: MRAS + flux estimator +
# SMC + MTPA + MLP; and one f32 master-slave pair step, dtc::pair) for thumbv7em-none-eabihf in
# release (opt-level 2, fat LTO, panic=abort) and prints its .text/.rodata/.data/.bss sizes, the
# static RAM, the code each step reaches (and what the pair step adds), and whether soft-float
# double routines (__adddf3, __muldf3, __aeabi_d*) or allocator code are linked or reachable from
# a step. Prints "SKIPPED: …" and exits 0
# when the target cannot be installed. Target dir: $CARGO_TARGET_DIR, else target/fw.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET=thumbv7em-none-eabihf
TEXT_BUDGET=$((32 * 1024))

if ! rustup target list --installed 2>/dev/null | grep -q "^${TARGET}\$" \
   && ! rustup target add "$TARGET" >/dev/null 2>&1; then
  echo "SKIPPED: the $TARGET target cannot be installed on this machine"
  exit 0
fi

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/fw}"
ELF="$CARGO_TARGET_DIR/$TARGET/release/evtraction-fw"
# First the single drive alone (feature `pair` off), kept aside for the comparison, then the
# default image with the pair step too.
cargo build --release --manifest-path crates/fw/Cargo.toml --target "$TARGET" --no-default-features
cp "$ELF" "$ELF-single"
cargo build --release --manifest-path crates/fw/Cargo.toml --target "$TARGET"

# Section sizes: llvm-size (any LLVM version), else readelf -S.
find_tool() { # first of the given names found on PATH or in the rust toolchain
  local n
  for n in "$@"; do
    if command -v "$n" >/dev/null 2>&1; then command -v "$n"; return 0; fi
  done
  return 1
}
SIZE=$(find_tool llvm-size llvm-size-{20,19,18,17,16,15,14} || true)
NM=$(find_tool llvm-nm llvm-nm-{20,19,18,17,16,15,14} arm-none-eabi-nm nm || true)
if [ -z "$SIZE" ] && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  apt-get install -y -qq llvm >/dev/null 2>&1 || true
  SIZE=$(find_tool llvm-size llvm-size-{20,19,18,17,16,15,14} || true)
  NM=$(find_tool llvm-nm llvm-nm-{20,19,18,17,16,15,14} nm || true)
fi

section_sizes() { # prints "name size" (decimal) for every section of ELF $1
  if [ -n "$SIZE" ]; then
    "$SIZE" -A -d "$1" | awk 'NF >= 3 && $1 ~ /^\./ { print $1, $2 }'
  else
    local rd name size
    rd=$(find_tool llvm-readelf llvm-readelf-{20,19,18,17,16,15,14} readelf)
    LC_ALL=C "$rd" -S -W "$1" | sed -n 's/^ *\[ *[0-9]*\] *//p' | awk '$1 ~ /^\./ { print $1, $5 }' \
      | while read -r name size; do echo "$name $((16#$size))"; done
  fi
}
get() { awk -v s="$1" '$1 == s { print $2; f = 1 } END { if (!f) print 0 }' <<<"$sizes"; }
sizes=$(section_sizes "$ELF-single")
text1=$(get .text); rodata1=$(get .rodata); data1=$(get .data); bss1=$(get .bss)
flash1=$(($(get .vector_table) + text1 + rodata1 + $(get .ARM.exidx) + data1))
sizes=$(section_sizes "$ELF")
text=$(get .text); rodata=$(get .rodata); data=$(get .data); bss=$(get .bss)
vt=$(get .vector_table); exidx=$(get .ARM.exidx)
flash=$((vt + text + rodata + exidx + data))

printf '%-28s %8s %8s %8s\n' "section ($TARGET, f32)" "bytes" "no pair" "pair +"
row() { printf '%-28s %8d %8d %8d\n' "$1" "$2" "$3" "$(($2 - $3))"; }
row .text "$text" "$text1"
row .rodata "$rodata" "$rodata1"
row .data "$data" "$data1"
row .bss "$bss" "$bss1"
row "flash (vectors+text+ro+data)" "$flash" "$flash1"
row "static RAM (.data+.bss)" "$((data + bss))" "$((data1 + bss1))"

if [ -n "$NM" ]; then
  syms=$("$NM" "$ELF" 2>/dev/null | awk '{ print $NF }')
  soft=$(grep -E '^(__(add|sub|mul|div)df3|__aeabi_d[a-z0-9]+|__aeabi_[ul]?[il]2d|__aeabi_f2d|__(extendsfdf2|truncdfsf2))$' <<<"$syms" | sort -u | tr '\n' ' ' || true)
  if [ -n "$soft" ]; then
    echo "soft-float double: linked ($soft)"
  else
    echo "soft-float double: no"
  fi
  # Which of it each controller step can reach: the direct-call graph (bl/b.w to a symbol) from
  # `Drive::step` (single DTNC drive) and from `Pair::step` (master–slave pair, dtc::pair), from the
  # disassembly, with the code bytes reachable (symbol sizes from nm -S) and those only the pair
  # step reaches (its contribution). Initialisation (f64 parameters converted to f32 once) may use
  # soft double; the steps should not.
  OBJDUMP=$(find_tool llvm-objdump llvm-objdump-{20,19,18,17,16,15,14} || true)
  if [ -n "$OBJDUMP" ] && command -v python3 >/dev/null 2>&1; then
    SYMSIZES=$(mktemp)
    trap 'rm -f "$SYMSIZES"' EXIT
    "$NM" -S "$ELF" 2>/dev/null >"$SYMSIZES" || true
    "$OBJDUMP" -d --no-show-raw-insn "$ELF" 2>/dev/null | python3 -c '
import re, sys
size = {}
for line in open(sys.argv[1]):
    f = line.split()
    if len(f) == 4 and f[2] in "tTwW":
        size[f[3]] = int(f[1], 16)
calls, fn = {}, None
for line in sys.stdin:
    m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
    if m:
        if not m.group(1).startswith("$"):
            fn = m.group(1)
            calls.setdefault(fn, set())
        continue
    m = re.search(r"\t(?:bl|blx|b|b\.w)\t(?:0x)?[0-9a-f]+ <([^>+]+)", line)
    if m and fn is not None:
        calls[fn].add(m.group(1))
soft = re.compile(r"^(__(add|sub|mul|div)df3|__aeabi_d[a-z0-9]+|__aeabi_[ul]?[il]2d|__aeabi_f2d|__(extendsfdf2|truncdfsf2))$")
def reach(tag):
    roots = [f for f in calls if tag in f]
    seen, todo = set(roots), list(roots)
    while todo:
        for g in calls.get(todo.pop(), ()):
            if g not in seen:
                seen.add(g)
                todo.append(g)
    return roots, seen
nbytes = lambda fns: sum(size.get(f, 0) for f in fns)
reached = {}
for name, tag in (("Drive::step", "5Drive4step"), ("Pair::step", "4Pair4step")):
    roots, seen = reach(tag)
    reached[name] = seen
    hit = sorted(g for g in seen if soft.match(g))
    if not roots:
        print("soft-float double in %s: not checked (%s not found)" % (name, name))
        continue
    own = nbytes(roots)
    print("%-28s %8d   (%d B in the step itself, %d functions reachable)" % (name + " code reachable", nbytes(seen), own, len(seen)))
    if hit:
        print("soft-float double in %s: YES (%s)" % (name, " ".join(hit)))
    else:
        print("soft-float double in %s: no" % name)
if reached.get("Drive::step") and reached.get("Pair::step"):
    only = reached["Pair::step"] - reached["Drive::step"]
    print("%-28s %8d   (%d functions not reachable from Drive::step)" % ("code only Pair::step reaches", nbytes(only), len(only)))
' "$SYMSIZES"
  fi
  if grep -qE '__rust_alloc|__rdl_alloc|__rg_alloc' <<<"$syms"; then
    echo "heap: allocator code is linked"
  else
    echo "heap: none (no allocator code linked)"
  fi
else
  echo "soft-float double: not checked (no nm tool found)"
fi

if [ "$text" -gt "$TEXT_BUDGET" ]; then
  echo "WARNING: .text $text B exceeds the $TEXT_BUDGET B budget"
fi
