/*
 * amsim_ipc_tap.h — amsim's own small C API for outside processes of `amsim run` (C99, usable
 * from C++): tap a named domain's telemetry (`amsim/telemetry`) and write its rows exactly as
 * amsim's CSV writer does. Implemented by the crate `amsim-ipc-capi` (ipc/capi:
 * libamsim_ipc_capi.so / .a; build it with `cargo build -p amsim-ipc-capi --release`), needed
 * because iceoryx2's own C bindings of 0.10 are not on crates.io. Example: examples/c/tap.c.
 *
 * Every function catches Rust panics and returns a status code; the message of a failure on
 * a handle is kept in that handle (amsim_tap_last_error) — there is no global state, so
 * several taps may live in one process (one thread per handle at a time).
 *
 * Permissions: amsim_tap_open makes the tap's own iceoryx2 files owner-only like the run's
 * (docs/ipc-protocol.md, "Permissions"); the caller's umask does not matter.
 */
#ifndef AMSIM_IPC_TAP_H
#define AMSIM_IPC_TAP_H

#include <stddef.h>
#include <stdint.h>

#include "amsim_ipc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes. */
#define AMSIM_OK 0       /* success; amsim_tap_next: a row was read */
#define AMSIM_TIMEOUT 1  /* amsim_tap_next: no row within the timeout, the run goes on */
#define AMSIM_END 2      /* amsim_tap_next: the run is over and every row it published was read */
#define AMSIM_ERROR (-1) /* failure: amsim_tap_last_error says why */

/* A tap of one run's telemetry (opaque). */
typedef struct amsim_tap amsim_tap;

/* A new, unopened tap; NULL only if memory ran out. Free it with amsim_tap_free. */
amsim_tap *amsim_tap_new(void);

/* Join the run of `amsim run --domain NAME` (prefix amsim-NAME_, as --domain derives it):
 * wait up to timeout_ms for its live info file $TMPDIR/amsim-iceoryx2/amsim-NAME.json, check
 * its layout and iceoryx2 versions, subscribe to amsim/telemetry and read amsim/control.
 * AMSIM_OK or AMSIM_ERROR. With `--wait-for-taps 1` the run holds go until this returns. */
int amsim_tap_open(amsim_tap *tap, const char *domain, uint64_t timeout_ms);

/* Block up to timeout_ms (in an iceoryx2 WaitSet, no busy loop) for the next row not yet
 * read, in sample order, and copy it into *row. AMSIM_OK, AMSIM_TIMEOUT, AMSIM_END (every row
 * of the run was read, or the run is stopping and no row came for 200 ms) or AMSIM_ERROR
 * (e.g. a row of another layout version). */
int amsim_tap_next(amsim_tap *tap, uint64_t timeout_ms, amsim_telemetry_msg *row);

/* Rows of a complete run (N + 1); 0 if the tap is not open. */
uint64_t amsim_tap_samples(const amsim_tap *tap);

/* Rows this tap never saw (dropped before it read them: realtime, or a tap stalled for 1 s). */
uint64_t amsim_tap_missed(const amsim_tap *tap);

/* The last error of `tap` ("" if none). Valid until the next call on `tap`. */
const char *amsim_tap_last_error(const amsim_tap *tap);

/* Close and free the tap (NULL is ignored). */
void amsim_tap_free(amsim_tap *tap);

/* Format `row` as one line of amsim's CSV (amsim's spelling of every number, ',' between the
 * 45 cells, '\n' at the end) into buf (len bytes, NUL-terminated). *written (if not NULL)
 * gets the line's length without the NUL, also when buf is too small (AMSIM_ERROR).
 * AMSIM_FORMAT_MAX bytes always suffice. AMSIM_ERROR also for a NULL row or columns != 45. */
int amsim_format_row(const amsim_telemetry_msg *row, char *buf, size_t len, size_t *written);

/* amsim's CSV header line (with its '\n') into buf, as amsim_format_row. */
int amsim_csv_header(char *buf, size_t len, size_t *written);

/* A buffer size that holds any formatted row or the header. */
#define AMSIM_FORMAT_MAX 1280

#ifdef __cplusplus
}
#endif

#endif /* AMSIM_IPC_TAP_H */
