/*
 * decode_pcap: every E2AP PDU of an isac-uav e2.pcap through FlexRIC's own
 * E2AP v2.03 decoding, built against a FlexRIC build the user supplies
 * (tools/flexric-check/check.sh compiles it; nothing of FlexRIC is here).
 *
 * Per frame, three checks, in the order a FlexRIC peer meets them:
 *   1. asn1c's APER decoder reads the whole PDU (aper_decode of E2AP-PDU);
 *   2. asn1c's constraint checker accepts the value (asn_check_constraints);
 *   3. FlexRIC's message decoder (e2ap_msg_dec_asn, with the asserts its
 *      default build keeps) returns, run in a child process so that an
 *      abort is reported for that frame and the rest are still checked.
 * One line per frame; the exit status is the number of failed frames
 * (capped at 100), 0 when every frame passes.
 */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "lib/e2ap/v2_03/e2ap_ap_asn.h"
#include "lib/e2ap/v2_03/dec/e2ap_msg_dec_asn.h"
#include "lib/e2ap/v2_03/ie/asn/E2AP-PDU.h"
#include "util/byte_array.h"

static uint32_t le32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint16_t be16(const uint8_t *p) { return (uint16_t)(p[0] << 8 | p[1]); }

/* The PDU inside one exported-PDU record: skip the tags up to end-of-options. */
static int pdu_of(const uint8_t *rec, size_t len, const uint8_t **pdu, size_t *pdu_len) {
  size_t at = 0;
  while (at + 4 <= len) {
    uint16_t tag = be16(rec + at), tag_len = be16(rec + at + 2);
    at += 4;
    if (tag == 0) {
      *pdu = rec + at;
      *pdu_len = len - at;
      return 0;
    }
    at += tag_len;
  }
  return -1;
}

/* 0 when FlexRIC's decoder returns; otherwise why not, in `why`. */
static int flexric_decodes(const uint8_t *pdu, size_t len, char *why, size_t why_len) {
  fflush(stdout);
  pid_t child = fork();
  if (child < 0) {
    snprintf(why, why_len, "fork: %s", strerror(errno));
    return -1;
  }
  if (child == 0) {
    e2ap_asn_t asn;
    init_ap_asn(&asn);
    byte_array_t ba = {.len = len, .buf = (uint8_t *)pdu};
    (void)e2ap_msg_dec_asn(&asn, ba);
    _exit(0);
  }
  int status = 0;
  if (waitpid(child, &status, 0) < 0) {
    snprintf(why, why_len, "waitpid: %s", strerror(errno));
    return -1;
  }
  if (WIFSIGNALED(status)) {
    snprintf(why, why_len, "FlexRIC's decoder died with signal %d (%s)", WTERMSIG(status),
             WTERMSIG(status) == 6 ? "an assert" : "not an assert");
    return -1;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    snprintf(why, why_len, "FlexRIC's decoder exited %d", WEXITSTATUS(status));
    return -1;
  }
  return 0;
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s e2.pcap\n", argv[0]);
    return 2;
  }
  FILE *f = fopen(argv[1], "rb");
  if (!f) {
    fprintf(stderr, "%s: %s\n", argv[1], strerror(errno));
    return 2;
  }
  uint8_t hdr[24];
  if (fread(hdr, 1, 24, f) != 24 || le32(hdr) != 0xa1b2c3d4 || le32(hdr + 20) != 252) {
    fprintf(stderr, "%s: not a little-endian pcap of exported PDUs (link type 252)\n", argv[1]);
    return 2;
  }
  int frames = 0, failed = 0;
  uint8_t rh[16];
  while (fread(rh, 1, 16, f) == 16) {
    uint32_t len = le32(rh + 8);
    uint8_t *rec = malloc(len ? len : 1);
    if (!rec || fread(rec, 1, len, f) != len) {
      fprintf(stderr, "%s: record %d truncated\n", argv[1], frames + 1);
      return 2;
    }
    frames++;
    const uint8_t *pdu = NULL;
    size_t pdu_len = 0;
    char why[256] = "";
    int ok = pdu_of(rec, len, &pdu, &pdu_len) == 0 && pdu_len > 0;
    if (!ok)
      snprintf(why, sizeof why, "no PDU after the exported-PDU tags");
    E2AP_PDU_t *v = NULL;
    if (ok) {
      asn_dec_rval_t r = aper_decode(NULL, &asn_DEF_E2AP_PDU, (void **)&v, pdu, pdu_len, 0, 0);
      if (r.code != RC_OK) {
        ok = 0;
        snprintf(why, sizeof why, "asn1c APER decode failed after %zu bits", (size_t)r.consumed);
      } else if ((r.consumed + 7) / 8 != pdu_len) {
        ok = 0;
        snprintf(why, sizeof why, "asn1c read %zu of %zu octets", (size_t)(r.consumed + 7) / 8, pdu_len);
      }
    }
    if (ok) {
      char err[200];
      size_t err_len = sizeof err;
      if (asn_check_constraints(&asn_DEF_E2AP_PDU, v, err, &err_len) != 0) {
        ok = 0;
        snprintf(why, sizeof why, "asn1c constraints: %s", err);
      }
    }
    if (v)
      ASN_STRUCT_FREE(asn_DEF_E2AP_PDU, v);
    if (ok && flexric_decodes(pdu, pdu_len, why, sizeof why) != 0)
      ok = 0;
    printf("frame %d: %zu octets: %s%s\n", frames, pdu_len, ok ? "ok" : "FAILED: ", why);
    failed += !ok;
    free(rec);
  }
  fclose(f);
  printf("%d frames, %d passed, %d failed\n", frames, frames - failed, failed);
  return failed > 100 ? 100 : failed;
}
