#!/bin/sh
# General English for the language model's pretraining, from WordNet 3.0 (Debian's wordnet-base):
# every gloss, every example sentence and every synonym set of two or more words, one per line.
# The instruction corpus has 44 words; this is about 1.7 million, among them the words the
# held-out paraphrases use ("elevate", "overturn", "pile") next to the ones the training
# paraphrases use ("lift or elevate", "pile, heap").
#
#   scripts/wordnet-text.sh OUT.txt [WORDNET_DIR]     (default /usr/share/wordnet)
set -eu

out=${1:?usage: wordnet-text.sh OUT.txt [WORDNET_DIR]}
dir=${2:-/usr/share/wordnet}
for pos in noun verb adj adv; do
  if [ ! -f "$dir/data.$pos" ]; then
    echo "wordnet-text: $dir/data.$pos is missing (install wordnet-base)" >&2
    exit 1
  fi
done

# A synset line: offset, lexicographer file, part of speech, the word count in hex, then each word
# with its lexical id, the pointers, and after " | " the gloss with its quoted examples.
tmp="$out.tmp"
for pos in noun verb adj adv; do
  grep -h '^[0-9]\{8\} ' "$dir/data.$pos"
done | awk '
  function hex(h) { return (index("0123456789abcdef", substr(h, 1, 1)) - 1) * 16 \
                           + index("0123456789abcdef", substr(h, 2, 1)) - 1 }
  {
    n = hex($4)
    if (n >= 2) {
      words = ""
      for (i = 0; i < n; i++) {
        w = $(5 + 2 * i)
        gsub(/_/, " ", w)
        sub(/\([a-z]*\)$/, "", w)  # adjective markers such as "(a)"
        words = words (i ? ", " : "") w
      }
      print words
    }
    gloss = $0
    sub(/^[^|]*\| */, "", gloss)
    count = split(gloss, parts, /; *"/)
    for (i = 1; i <= count; i++) {
      s = parts[i]
      gsub(/"/, "", s)
      sub(/^ +/, "", s)
      sub(/[ ;]+$/, "", s)
      if (length(s) > 3) print s
    }
  }' > "$tmp"
mv "$tmp" "$out"
echo "wordnet-text: $(wc -l < "$out") lines, $(wc -w < "$out") words in $out"
