/*
 * tap.c — record an amsim run's telemetry to a CSV from C, through amsim's C API
 * (ipc/include/amsim_ipc_tap.h, library amsim-ipc-capi).
 *
 *   amsim run --domain demo --wait-for-taps 1 -o out   # terminal 1
 *   ./tap demo rows.csv                                # terminal 2
 *
 * Build (from the repository root):
 *   cargo build -p amsim-ipc-capi --release
 *   cc -std=c99 -Wall -Iipc/include examples/c/tap.c -Ltarget/release -lamsim_ipc_capi \
 *      -Wl,-rpath,$PWD/target/release -o tap
 *
 * Each telemetry message is one whole row of the run's CSV; the rows are written with amsim's
 * own number spelling (amsim_format_row), so with --wait-for-taps 1 in lockstep the file
 * equals amsim's CSV byte for byte (tests/ipc_c_tap.rs). In realtime a tap that falls behind
 * loses the oldest rows; the tap says how many it missed.
 *
 * Exit status: 0 when the run ended and no row was missed, 2 when rows are missing, 1 on an
 * error (message on stderr).
 */
#include <stdio.h>
#include <stdlib.h>

#include "amsim_ipc_tap.h"

static int fail(amsim_tap *tap, const char *what) {
    fprintf(stderr, "error: tap: %s: %s\n", what, amsim_tap_last_error(tap));
    amsim_tap_free(tap);
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: %s DOMAIN OUT.csv [TIMEOUT_S]\n", argv[0]);
        return 1;
    }
    uint64_t timeout_ms = (argc == 4 ? strtoull(argv[3], NULL, 10) : 30) * 1000u;
    amsim_tap *tap = amsim_tap_new();
    if (tap == NULL) {
        fprintf(stderr, "error: tap: out of memory\n");
        return 1;
    }
    if (amsim_tap_open(tap, argv[1], timeout_ms) != AMSIM_OK) {
        return fail(tap, "opening the domain");
    }
    FILE *out = fopen(argv[2], "w");
    if (out == NULL) {
        perror(argv[2]);
        amsim_tap_free(tap);
        return 1;
    }
    char line[AMSIM_FORMAT_MAX];
    size_t n = 0;
    if (amsim_csv_header(line, sizeof line, &n) != AMSIM_OK || fwrite(line, 1, n, out) != n) {
        fclose(out);
        return fail(tap, "writing the header");
    }
    uint64_t seen = 0;
    amsim_telemetry_msg row;
    for (;;) {
        int st = amsim_tap_next(tap, timeout_ms, &row);
        if (st == AMSIM_END) {
            break;
        }
        if (st == AMSIM_TIMEOUT) {
            fclose(out);
            fprintf(stderr, "error: tap: no row for %llu ms\n", (unsigned long long)timeout_ms);
            amsim_tap_free(tap);
            return 1;
        }
        if (st != AMSIM_OK) {
            fclose(out);
            return fail(tap, "reading a row");
        }
        if (amsim_format_row(&row, line, sizeof line, &n) != AMSIM_OK ||
            fwrite(line, 1, n, out) != n) {
            fclose(out);
            return fail(tap, "writing a row");
        }
        seen++;
    }
    uint64_t samples = amsim_tap_samples(tap);
    uint64_t missed = amsim_tap_missed(tap);
    amsim_tap_free(tap);
    if (fclose(out) != 0) {
        perror(argv[2]);
        return 1;
    }
    fprintf(stderr, "tap: %llu rows of %llu written to %s, %llu missed\n",
            (unsigned long long)seen, (unsigned long long)samples, argv[2],
            (unsigned long long)missed);
    return (missed == 0 && seen > 0) ? 0 : 2;
}
