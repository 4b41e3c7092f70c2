/*
 * case_int.h -- what the case_*.c files share (internal to them).
 *
 * A case goes through four phases, one file each:
 *   lib/case_parse.c     text or file to a JSON document, syntax errors with
 *                        their line and column;
 *   lib/case_validate.c  the schema walk (lib/schema.c): unknown and duplicate
 *                        keys, types, ranges, required keys, conditions; it
 *                        builds the effective document (values plus defaults);
 *   lib/case_compile.c   the effective document into a cfg_case, with the rules
 *                        that involve several keys, the geometry and the
 *                        time step;
 *   lib/case_summary.c   the text `sphsoil check` prints for a valid case.
 * lib/case.c runs them (case_run_validation) and answers the public getters;
 * lib/case_set.c edits the document by path (sphsoil_case_set_*).  This
 * file and lib/case_util.c hold the pieces all of them use: a growing text
 * buffer, JSON paths, and the error list of a case handle.
 *
 * Every error is a (path, rule) pair; the path is that of the user's
 * document ("materials[1].poisson", "" for the document itself).
 */
#ifndef SPHSOIL_CASE_INT_H
#define SPHSOIL_CASE_INT_H

#include <cjson/cJSON.h>
#include <stddef.h>

#include "config.h"
#include "sphsoil.h"

#define CASE_PATH_LEN 512
#define CASE_MSG_LEN 512
#define CASE_MAX_DEPTH 16

/* The public case handle (opaque outside the case_*.c files). */
struct sphsoil_case {
  void *doc;      /* cJSON document as given / as set */
  char *base_dir; /* for relative file names */
  int valid;
  size_t nerrors, caperrors;
  char **err_path, **err_msg;
  char *errmsg_all; /* joined lines */
  char *summary;
  cfg_case *cfg; /* compiled when valid */
  size_t nparticles;
  double est_steps;
  char name[CFG_NAME_MAX]; /* the case name as far as it could be read */
};

/* ---- text ---- */

/* A growing string; nomem is set (and the text left as it was) when an
 * allocation fails.  Start from {0}; free(s) when done. */
typedef struct case_buf {
  char *s;
  size_t len, cap;
  int nomem;
} case_buf;

#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
void case_bprintf(case_buf *b, const char *fmt, ...);

/* malloc'd copy of s (NULL when out of memory). */
char *case_strdup(const char *s);

/* Copy a name into a CFG_NAME_MAX buffer, cut to fit (src may be NULL). */
void case_copy_name(char dst[CFG_NAME_MAX], const char *src);

/* ---- JSON paths (CASE_PATH_LEN buffers; longer paths are cut) ---- */

#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
void case_pathf(char *out, const char *fmt, ...);
/* parent.key, or key at the root */
void case_join_key(char *out, const char *parent, const char *key);
/* parent[i] */
void case_join_index(char *out, const char *parent, size_t i);

/* "a number", "an object", ... for messages ("nothing" for NULL). */
const char *case_json_type(const cJSON *j);

/* ---- errors ---- */

/* The state of one validation. */
typedef struct case_vctx {
  sphsoil_case *c; /* the errors go to c->err_path, c->err_msg */
  int nomem;
  const char *base_dir;
  int material_only;            /* case_material_from_json: the name is optional */
  cJSON *stack[CASE_MAX_DEPTH]; /* effective objects from the root down */
} case_vctx;

void case_add_error_str(case_vctx *v, const char *path, const char *msg);
#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
void case_add_error(case_vctx *v, const char *path, const char *fmt, ...);

/* Is there an error at prefix or below it? */
int case_has_error_under(const sphsoil_case *c, const char *prefix);

/* Drop the error list of c. */
void case_clear_errors(sphsoil_case *c);
/* Drop the errors, the compiled case and the summary of c. */
void case_clear_results(sphsoil_case *c);
/* Join the errors into c->errmsg_all, one "path: rule" line each; 0 or -1
 * when out of memory. */
int case_build_errmsg(sphsoil_case *c);
/* A single error on a handle without a document (parse or I/O failure). */
sphsoil_status case_set_single_error(sphsoil_case *c, const char *msg);

/* ---- the phases ---- */

/* Validate the user's object user (may be NULL: only defaults) against the
 * schema entries below pattern ("" for a case, "materials[]" for one
 * material) into eff, the effective object; v->stack[0] must be eff. */
void case_walk(case_vctx *v, const cJSON *user, cJSON *eff, const char *pattern);

/* Compile the effective document root into a new cfg (never NULL unless
 * out of memory); the rules between keys report into v.  *count gets the
 * number of particles when the geometry could be filled. */
cfg_case *case_compile(case_vctx *v, const cJSON *root, size_t *count);
/* One material object m (effective) at path into out; the rules between
 * its keys report into v. */
void case_compile_material(case_vctx *v, const cJSON *m, const char *path, cfg_material *out);
/* Estimated initial time step: the fixed dt, or cfl h / c_max (s). */
double case_estimate_dt(const cfg_case *cfg);

/* The summary text of a valid case (NULL when out of memory). */
char *case_summary_text(const cfg_case *cfg, size_t nparticles, double est_steps);

/* Validate c->doc (not NULL): errors, or the compiled case and summary. */
sphsoil_status case_run_validation(sphsoil_case *c);

#endif
