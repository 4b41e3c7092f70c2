/*
 * h5util.h -- HDF5 helpers shared by the result writer (h5out.c) and the
 * result reader (result.c) (internal).
 *
 * Error printing: HDF5 prints its error stack to stderr by default.  The
 * library must never print, and must not change process-global state a
 * host program relies on, so every function that calls HDF5 brackets the
 * calls with h5util_quiet_begin / h5util_quiet_end: the automatic error
 * handler of the default stack is saved, replaced by one that prints
 * nothing and keeps the innermost message of the first failure, and
 * restored afterwards.  Debian's HDF5 is built thread-safe
 * (H5_HAVE_THREADSAFE), and there the default error stack, and so this
 * setting, is per thread.  Capturing at the failure matters: every HDF5 API
 * call clears the stack on entry, so by the time the cleanup (H5Sclose, ...)
 * has run, the stack no longer says what failed.
 * h5util_error_detail hands the captured message out ("Permission denied",
 * "unable to open file: name = ...").
 */
#ifndef SPHSOIL_H5UTIL_H
#define SPHSOIL_H5UTIL_H

#include <stddef.h>

#include <hdf5.h>

/* Layout version of the result file (root attribute schema_version). */
#define H5UTIL_RESULT_SCHEMA 1
/* 0 .. N-1, for the XDMF topology (see xdmf.c). */
#define H5UTIL_CONNECTIVITY "/xdmf_connectivity"

typedef struct h5util_quiet {
  H5E_auto2_t func; /* the handler in force before begin */
  void *data;
  char detail[512]; /* first failure's message since begin or the last take */
} h5util_quiet;

void h5util_quiet_begin(h5util_quiet *q);
void h5util_quiet_end(const h5util_quiet *q);

/* The message of the first HDF5 failure since quiet_begin (or the previous
 * call), or "" if none; it is forgotten afterwards.  Falls back to the
 * current error stack outside a quiet section. */
void h5util_error_detail(char *buf, size_t len);

/*
 * Open an HDF5 file read-only.  HDF5 1.10 takes an flock on open; a file
 * that another process has open for writing is exclusively locked, so the
 * first open fails.  It is then retried with file locking disabled for this
 * open only (H5Pset_file_locking, HDF5 >= 1.10.7), which reads what the
 * writer has flushed so far.  *unlocked is set to 1 when that happened.
 * Returns the file id or H5I_INVALID_HID with the HDF5 detail in detail.
 * Call between quiet_begin/end.
 */
hid_t h5util_open_read(const char *path, int *unlocked, char *detail, size_t len);

/* 1 when the link name exists below loc (no error for missing parents). */
int h5util_exists(hid_t loc, const char *name);

/* Read a string attribute (variable- or fixed-length) of obj; the result
 * is malloc'ed and NUL-terminated.  0, -1 if missing or not a string,
 * -2 on out-of-memory. */
int h5util_read_string_attr(hid_t obj, const char *name, char **out);
/* The same for a scalar (or 1-D char) string dataset at loc/name. */
int h5util_read_string_dataset(hid_t loc, const char *name, char **out);
/* Read a numeric scalar attribute converted to double / long long.  0 or -1. */
int h5util_read_double_attr(hid_t obj, const char *name, double *out);
int h5util_read_llong_attr(hid_t obj, const char *name, long long *out);

/* Write a scalar variable-length UTF-8 string attribute, replacing any
 * existing attribute of that name.  0 or -1. */
int h5util_write_string_attr(hid_t obj, const char *name, const char *value);

/* The names of the links in group loc/name (malloc'ed array of malloc'ed
 * strings), in creation order when asked and the group tracks it, else in
 * increasing name order.  Returns 0; 1 when the group is missing (*n = 0,
 * *names = NULL); -1 on HDF5 failure; -2 out of memory. */
int h5util_list_group(hid_t loc, const char *name, int creation_order, char ***names, size_t *n);
void h5util_free_names(char **names, size_t n);
/* Drop the names that are not frame names (all digits, 6 or more), keeping
 * the order; returns the new count. */
size_t h5util_keep_frame_names(char **names, size_t n);

/* printf into err (errlen bytes; err may be NULL). */
void h5util_set_err(char *err, size_t errlen, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* The message of a failed HDF5 call: "PATH: WHAT OBJECT: DETAIL", with the
 * detail of h5util_error_detail (object may be NULL). */
void h5util_set_h5err(char *err, size_t errlen, const char *what, const char *path,
                      const char *object);

/* Copy with truncation, always NUL-terminated (len > 0). */
void h5util_strlcpy(char *dst, const char *src, size_t len);

#endif
