#!/bin/sh
# tests/fuzz/seeds.sh SRCDIR OUTDIR — build the seed corpora for the fuzz
# harnesses in OUTDIR/{xml,expr,cli}:
#   xml   models/*.xml, tests/xml/*.xml, tests/models/*.xml, tests/fuzz/regress/xml/*
#   expr  tests/fuzz/seed/expr/* and tests/fuzz/regress/expr/*, plus every
#         attribute value of the models that looks like an expression
#   cli   tests/fuzz/seed/cli/* and tests/fuzz/regress/cli/*
set -eu
src=$1
out=$2
mkdir -p "$out/xml" "$out/expr" "$out/cli"
for f in "$src"/models/*.xml "$src"/tests/xml/*.xml "$src"/tests/models/*.xml \
         "$src"/tests/fuzz/regress/xml/*; do
  [ -f "$f" ] || continue
  d=$(dirname "$f"); d=$(basename "$d")
  cp "$f" "$out/xml/$d-$(basename "$f")"
done
for k in expr cli; do
  for f in "$src"/tests/fuzz/seed/$k/* "$src"/tests/fuzz/regress/$k/*; do
    [ -f "$f" ] && cp "$f" "$out/$k/$(basename "$f")"
  done
done
# attribute values of value/when/center/com/... attributes, one file each
n=0
for f in "$src"/models/*.xml "$src"/tests/models/*.xml; do
  [ -f "$f" ] || continue
  grep -o '\(value\|when\|center\|com\|radius\|mass\|inertia\|rate\|stiffness\|damping\|rest\|min\|max\|gravity\|slope\|guess\)="[^"]*"' "$f" |
    sed 's/^[a-z]*="//; s/"$//; s/&gt;/>/g; s/&lt;/</g; s/&amp;/\&/g' |
    sort -u |
    while IFS= read -r e; do
      n=$((n + 1))
      printf '%s' "$e" > "$out/expr/attr-$(basename "$f" .xml)-$n"
    done
done
