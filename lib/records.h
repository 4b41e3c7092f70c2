/*
 * records.h -- ground-motion records (internal).
 *
 * Formats:
 *  - two_column: one "time acceleration" pair per line, separated by
 *    whitespace and/or a comma; '#' starts a comment; blank lines are
 *    ignored.  Times in s, strictly increasing.
 *  - at2: PEER NGA strong-motion database format.  Four header lines; the
 *    fourth gives the number of points and the time step, either
 *    "NPTS=  5590, DT= .0050 SEC" or the older "5590    0.0050    NPTS, DT".
 *    Then NPTS acceleration values (in g in the PEER files), several per
 *    line; sample i is at t = i DT.
 * Values are multiplied by factor (REC_G for a record in g, 1 for m/s^2).
 * Errors name the line ("line 7: ...").  Nothing is printed.
 */
#ifndef SPHSOIL_RECORDS_H
#define SPHSOIL_RECORDS_H

#include <stddef.h>

#include "config.h"

#define REC_G 9.80665 /* standard gravity, m/s^2 */

typedef enum { REC_TWO_COLUMN = 0, REC_AT2 = 1 } rec_format;

/* Parse NUL-terminated text into out (allocated; free with rec_free).
 * Returns 0, or -1 with a message in err (out is then empty). */
int rec_parse_two_column(const char *text, double factor, cfg_record *out, char *err,
                         size_t errlen);
int rec_parse_at2(const char *text, double factor, cfg_record *out, char *err, size_t errlen);

/* Read and parse a file; an unreadable file gives "cannot read 'path': ...". */
int rec_read_file(const char *path, rec_format format, double factor, cfg_record *out, char *err,
                  size_t errlen);

/* Index of the first time that does not increase (0 if all do). */
size_t rec_first_nonincreasing(const cfg_record *r);

void rec_free(cfg_record *r);

#endif
