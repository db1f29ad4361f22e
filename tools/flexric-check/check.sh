#!/usr/bin/env bash
# Every E2AP PDU of an e2.pcap through FlexRIC's own E2AP v2.03 decoding:
# asn1c's APER decoder, its constraint checker, and FlexRIC's message decoder
# with its asserts (decode_pcap.c says what each frame is checked for).
#
#   tools/flexric-check/check.sh FLEXRIC_SRC FLEXRIC_BUILD e2.pcap
#
# FLEXRIC_SRC is a FlexRIC checkout and FLEXRIC_BUILD its CMake build
# directory (E2AP_VERSION=E2AP_V2, ASN encoding: FlexRIC's defaults); the
# harness links the build's libnear_ric.a. Nothing of FlexRIC is copied
# here. Exit status: 0 when every frame passes, else decode_pcap's count of
# failed frames; 2 for a missing input.
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: $0 FLEXRIC_SRC FLEXRIC_BUILD e2.pcap" >&2
  exit 2
fi
src=$1 build=$2 pcap=$3
lib="$build/src/ric/libnear_ric.a"
for need in "$src/src/lib/e2ap/v2_03/dec/e2ap_msg_dec_asn.h" "$lib" "$pcap"; do
  if [ ! -e "$need" ]; then
    echo "$0: $need not found" >&2
    exit 2
  fi
done
here=$(cd "$(dirname "$0")" && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cc -O1 -o "$out/decode_pcap" "$here/decode_pcap.c" \
  -I "$src/src" -I "$src/src/lib/e2ap/v2_03/ie/asn" \
  -DASN -DE2AP_V2 -DASN_DISABLE_OER_SUPPORT -DASN_DISABLE_JER_SUPPORT \
  "$lib" -lsctp -lpthread -ldl -lm
"$out/decode_pcap" "$pcap"
