/*
 * checkpoint.c -- writing and reading checkpoints (checkpoint.h; the file
 * format and the guarantees: docs/restart.md).
 *
 * Exactness.  The run loop (lib/sim.c) takes its checkpoints at the end of
 * a step after a locality reordering, which drops the neighbour list: the
 * next step rebuilds it in the uninterrupted run as in the resumed one, so
 * the list (and its Verlet skin, which depends on saved members only) is
 * the same.  Everything else the next step reads is in the file.
 */
#include "checkpoint.h"

#include <errno.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "h5out.h"
#include "loads.h"

#define CKPT_MAGIC "sphsoil-ckpt\n\032\0"
#define CKPT_MAGIC_LEN 16
#define CKPT_FORMAT 1u
#define CKPT_ORDER 0x01020304u

/* ==========================================================================
 * THE CHECKPOINTED STATE OF THE HANDLE.
 *
 * Every member of struct sphsoil_sim (sim_state.h) is listed here exactly
 * once, as
 *   SAVED(m)         written and read back byte for byte (nested structs
 *                    whole: a member added to energy_book or stage_log is
 *                    saved without an edit here);
 *   OTHER(m, K, why) not written as bytes: K is
 *     CK_ARRAY   an array written below (ckpt_write / ckpt_apply): the
 *                particles (every entry of particles_fields, so every
 *                field of FIELDS in lib/particles.c), the stage log, the
 *                series, the inverse permutation, the monitors' state;
 *     CK_CASE    rebuilt from the case by sphsoil_sim_create;
 *     CK_REBUILT recomputed after reading (the base motion table, the
 *                neighbour list);
 *     CK_SCRATCH overwritten before it is next read;
 *     CK_CONTROL how the caller runs it (threads, output, callbacks,
 *                timers), not the simulated state.
 * tests/test_restart.c calls ckpt_layout_check, which fails when a member
 * of the struct is missing here: add it as SAVED, or as OTHER saying why
 * the next step does not need it.
 * ======================================================================== */
enum { CK_SAVED, CK_ARRAY, CK_CASE, CK_REBUILT, CK_SCRATCH, CK_CONTROL };

#define SIM_STATE(SAVED, OTHER)                                                                    \
  OTHER(cfg, CK_CASE, "the case stored in the checkpoint")                                         \
  OTHER(errmsg, CK_CONTROL, "message of the last failed call")                                     \
  SAVED(stop_reason)                                                                               \
  OTHER(nthreads, CK_CONTROL, "results do not depend on it")                                       \
  OTHER(threads_max, CK_CONTROL, "results do not depend on it")                                    \
  OTHER(threads_fixed, CK_CONTROL, "results do not depend on it")                                  \
  OTHER(team, CK_CONTROL, "measured again")                                                        \
  OTHER(omp_min_heavy, CK_CONTROL, "tuning; results do not depend on it")                          \
  OTHER(omp_min_light, CK_CONTROL, "tuning")                                                       \
  OTHER(dynamic_min, CK_CONTROL, "tuning")                                                         \
  OTHER(lanes, CK_CONTROL, "SIMD level; results do not depend on it")                              \
  OTHER(calib, CK_CONTROL, "variant timing (calibrate.h); measured again")                         \
  SAVED(cs_uniform)                                                                                \
  SAVED(any_constraint)                                                                            \
  SAVED(state_serial)                                                                              \
  SAVED(check_step)                                                                                \
  SAVED(check_serial)                                                                              \
  SAVED(check_vmax)                                                                                \
  OTHER(p, CK_ARRAY, "particles_fields")                                                           \
  OTHER(mats, CK_CASE, "mat_prepare of the case's materials")                                      \
  OTHER(k, CK_CASE, "kernel of the case")                                                          \
  OTHER(nbr, CK_REBUILT, "dropped by the reordering before each checkpoint")                       \
  OTHER(nbr_skin, CK_CASE, "from dx")                                                              \
  OTHER(per, CK_CASE, "periodicity of the case")                                                   \
  OTHER(max_cells, CK_CASE, "from the particle count")                                             \
  SAVED(t)                                                                                         \
  SAVED(dt)                                                                                        \
  SAVED(step)                                                                                      \
  SAVED(stage)                                                                                     \
  SAVED(stage_t0)                                                                                  \
  OTHER(end_time, CK_CASE, "sum of the stage durations")                                           \
  SAVED(stage_ke_peak)                                                                             \
  SAVED(finished)                                                                                  \
  OTHER(stages, CK_ARRAY, "the stage log")                                                         \
  SAVED(prev_ke)                                                                                   \
  OTHER(series, CK_ARRAY, "the series so far")                                                     \
  SAVED(next_series_t)                                                                             \
  SAVED(next_frame_t)                                                                              \
  SAVED(last_frame_step)                                                                           \
  SAVED(last_series_step)                                                                          \
  OTHER(out, CK_CONTROL, "the result file, reopened by sphsoil_sim_resume_output")                 \
  OTHER(out_path, CK_CONTROL, "its name")                                                          \
  SAVED(energy)                                                                                    \
  OTHER(timers, CK_CONTROL, "phase times of this process")                                         \
  OTHER(work, CK_SCRATCH, "sums' scratch")                                                         \
  OTHER(parts, CK_SCRATCH, "sums' block partials")                                                 \
  SAVED(visc_sum)                                                                                  \
  OTHER(split, CK_SCRATCH, "par_split_update at each step")                                        \
  OTHER(inv_id, CK_ARRAY, "case order -> solver order")                                            \
  SAVED(reorder_every)                                                                             \
  OTHER(c_max, CK_CASE, "from the materials")                                                      \
  SAVED(bbox0)                                                                                     \
  OTHER(frame_buf, CK_SCRATCH, "frame buffer")                                                     \
  OTHER(frame_ibuf, CK_SCRATCH, "frame buffer")                                                    \
  OTHER(base_vel_table, CK_REBUILT, "loads_base_prepare of the current stage")                     \
  OTHER(body_vel, CK_SCRATCH, "loads_kick_table at each kick")                                     \
  OTHER(body_uniform, CK_SCRATCH, "loads_kick_table at each kick")                                 \
  OTHER(base_n, CK_REBUILT, "loads_base_prepare")                                                  \
  OTHER(base_step, CK_REBUILT, "loads_base_prepare")                                               \
  OTHER(nwall, CK_CASE, "walls_init")                                                              \
  OTHER(wall_buf, CK_SCRATCH, "walls_velocity rewrites it (the partner: a search hint)")           \
  SAVED(wall_primed)                                                                               \
  OTHER(ncontact, CK_CASE, "contact_init")                                                         \
  OTHER(ct_sep, CK_CASE, "contact_init")                                                           \
  OTHER(ct_geo, CK_CASE, "contact_init, from the case's lattice")                                  \
  OTHER(ct_cell, CK_SCRATCH, "contact_forces rebuilds the cells each call")                        \
  OTHER(ct_power, CK_SCRATCH, "contact_forces")                                                    \
  OTHER(monitor_point, CK_ARRAY, "the followed particles")                                         \
  OTHER(monitor_v0, CK_ARRAY, "the reference volumes")                                             \
  OTHER(ckpt_path, CK_CONTROL, "set by the caller")                                                \
  SAVED(ckpt_every)                                                                                \
  SAVED(ckpt_every_wall)                                                                           \
  SAVED(ckpt_next_t)                                                                               \
  OTHER(ckpt_last_wall, CK_CONTROL, "wall clock of this process")                                  \
  OTHER(ckpt_count, CK_CONTROL, "of this handle")                                                  \
  OTHER(ckpt_seconds, CK_CONTROL, "of this handle")                                                \
  OTHER(ckpt_from_step, CK_CONTROL, "set when reading")                                            \
  OTHER(ckpt_from_t, CK_CONTROL, "set when reading")                                               \
  OTHER(ckpt_from_frames, CK_CONTROL, "set when reading (section out.frames)")                     \
  OTHER(stop_requested, CK_CONTROL, "stop request")                                                \
  OTHER(progress_fn, CK_CONTROL, "callback")                                                       \
  OTHER(progress_user, CK_CONTROL, "callback")                                                     \
  OTHER(progress_interval, CK_CONTROL, "callback")                                                 \
  OTHER(progress_last_wall, CK_CONTROL, "callback")                                                \
  SAVED(wall_in_advance)                                                                           \
  SAVED(prog_time)                                                                                 \
  SAVED(prog_dt)                                                                                   \
  SAVED(prog_ke)                                                                                   \
  SAVED(prog_step)                                                                                 \
  SAVED(prog_stage)

typedef struct member {
  const char *name;
  size_t offset, size, align;
  int kind;
} member;

#define MEMBER(m, K)                                                                               \
  {#m, offsetof(struct sphsoil_sim, m), sizeof(((struct sphsoil_sim *)0)->m),                      \
   __alignof__(((struct sphsoil_sim *)0)->m), K},
#define M_SAVED(m) MEMBER(m, CK_SAVED)
#define M_OTHER(m, K, why) MEMBER(m, K)
static const member members[] = {SIM_STATE(M_SAVED, M_OTHER)};
#undef M_SAVED
#undef M_OTHER
#undef MEMBER
#define NMEMBERS (sizeof members / sizeof members[0])
/* ======================= end of the checkpointed state ==================== */

static void set_err(char *err, size_t errlen, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
  va_list ap;
  if (!err || !errlen)
    return;
  va_start(ap, fmt);
  vsnprintf(err, errlen, fmt, ap);
  va_end(ap);
}

int ckpt_layout_check(char *err, size_t errlen)
{
  size_t end = 0;
  for (size_t i = 0; i < NMEMBERS; i++) {
    const member *m = &members[i];
    const size_t want = (end + m->align - 1) / m->align * m->align;
    if (m->offset != want) {
      set_err(err, errlen,
              "struct sphsoil_sim: %zu bytes before member %s are not in the checkpoint's "
              "member list (lib/checkpoint.c, SIM_STATE)",
              m->offset - end, m->name);
      return -1;
    }
    end = m->offset + m->size;
  }
  if (sizeof(struct sphsoil_sim) - end >= __alignof__(struct sphsoil_sim)) {
    set_err(err, errlen,
            "struct sphsoil_sim: %zu bytes after member %s are not in the checkpoint's member "
            "list (lib/checkpoint.c, SIM_STATE)",
            sizeof(struct sphsoil_sim) - end, members[NMEMBERS - 1].name);
    return -1;
  }
  /* struct particles: n, then one pointer per entry of particles_fields */
  if (sizeof(particles) != sizeof(size_t) + particles_nfields * sizeof(void *)) {
    set_err(err, errlen,
            "struct particles has %zu bytes, particles_fields lists %zu arrays (%zu bytes): add "
            "the new array to FIELDS in lib/particles.c",
            sizeof(particles), particles_nfields,
            sizeof(size_t) + particles_nfields * sizeof(void *));
    return -1;
  }
  for (size_t i = 0; i < particles_nfields; i++)
    if (particles_fields[i].offset != sizeof(size_t) + i * sizeof(void *)) {
      size_t k = 0;
      while (k < particles_nfields &&
             particles_fields[k].offset != sizeof(size_t) + i * sizeof(void *))
        k++;
      if (k == particles_nfields) {
        set_err(err, errlen, "struct particles: the pointer at byte %zu is not in particles_fields",
                sizeof(size_t) + i * sizeof(void *));
        return -1;
      }
    }
  return 0;
}

/* ---- writing ------------------------------------------------------------ */

typedef struct writer {
  FILE *f;
  uint64_t hash; /* FNV-1a 64 of every byte written */
  size_t bytes, limit;
  int failed, cut;
} writer;

static void w_bytes(writer *w, const void *data, size_t len)
{
  if (w->failed || w->cut)
    return;
  const unsigned char *b = data;
  if (w->limit && w->bytes + len > w->limit) {
    len = w->limit - w->bytes;
    w->cut = 1;
  }
  for (size_t i = 0; i < len; i++) {
    w->hash ^= b[i];
    w->hash *= 1099511628211ull;
  }
  if (len && fwrite(b, 1, len, w->f) != len)
    w->failed = 1;
  w->bytes += len;
}

static void w_section(writer *w, const char *name, const void *data, size_t len)
{
  const uint32_t nl = (uint32_t)strlen(name);
  const uint64_t l = len;
  w_bytes(w, &nl, sizeof nl);
  w_bytes(w, name, nl);
  w_bytes(w, &l, sizeof l);
  w_bytes(w, data, len);
}

static void w_string(writer *w, const char *name, const char *s)
{
  w_section(w, name, s ? s : "", s ? strlen(s) : 0);
}

static void write_state(writer *w, const sphsoil_sim *s)
{
  const uint32_t hdr[2] = {CKPT_FORMAT, CKPT_ORDER};
  const double one = 1.0;
  char name[96];
  w_bytes(w, CKPT_MAGIC, CKPT_MAGIC_LEN);
  w_bytes(w, hdr, sizeof hdr);
  w_bytes(w, &one, sizeof one);
  w_string(w, "library", SPHSOIL_VERSION_STRING);
  w_string(w, "case", s->cfg->effective_json);
  w_string(w, "base_dir", s->cfg->base_dir);
  w_section(w, "n", &s->p.n, sizeof s->p.n);
  const size_t nframes = h5out_frame_count(s->out);
  w_section(w, "out.frames", &nframes, sizeof nframes);
  for (size_t i = 0; i < NMEMBERS; i++)
    if (members[i].kind == CK_SAVED) {
      snprintf(name, sizeof name, "s.%s", members[i].name);
      w_section(w, name, (const char *)s + members[i].offset, members[i].size);
    }
  /* the CK_ARRAY members */
  for (size_t i = 0; i < particles_nfields; i++) {
    const particles_field *pf = &particles_fields[i];
    const void *a = particles_array(&s->p, pf);
    if (!a)
      continue;
    snprintf(name, sizeof name, "p.%s", pf->name);
    w_section(w, name, a, s->p.n * pf->per_particle * pf->elem_size);
  }
  w_section(w, "stages", s->stages, s->cfg->nstages * sizeof *s->stages);
  w_section(w, "series.ncols", &s->series.ncols, sizeof s->series.ncols);
  w_section(w, "series.data", s->series.data,
            s->series.nrows * s->series.ncols * sizeof *s->series.data);
  w_section(w, "inv_id", s->inv_id, s->p.n * sizeof *s->inv_id);
  w_section(w, "monitor_point", s->monitor_point, s->cfg->nmonitors * sizeof *s->monitor_point);
  w_section(w, "monitor_v0", s->monitor_v0, s->cfg->nmonitors * sizeof *s->monitor_v0);
  /* the end: the hash of everything before this section */
  const uint64_t h = w->hash;
  w_section(w, "end", &h, sizeof h);
}

int ckpt_write(const sphsoil_sim *s, const char *path, size_t limit, char *err, size_t errlen)
{
  const size_t pl = strlen(path);
  char *tmp = malloc(pl + 5);
  if (!tmp) {
    set_err(err, errlen, "out of memory");
    return -1;
  }
  memcpy(tmp, path, pl);
  memcpy(tmp + pl, ".tmp", 5);
  writer w = {NULL, 1469598103934665603ull, 0, limit, 0, 0};
  w.f = fopen(tmp, "wb");
  if (!w.f) {
    set_err(err, errlen, "cannot write checkpoint %s: %s", tmp, strerror(errno));
    free(tmp);
    return -1;
  }
  setvbuf(w.f, NULL, _IOFBF, 1 << 20);
  errno = 0;
  write_state(&w, s);
  if (w.cut) {
    /* as a crash would leave it: the temporary file, half written */
    fflush(w.f);
    fclose(w.f);
    free(tmp);
    return -2;
  }
  int e = w.failed ? (errno ? errno : EIO) : 0;
  if (!e && fflush(w.f) != 0)
    e = errno ? errno : EIO;
  if (!e && fsync(fileno(w.f)) != 0)
    e = errno ? errno : EIO;
  if (fclose(w.f) != 0 && !e)
    e = errno ? errno : EIO;
  if (!e && rename(tmp, path) != 0)
    e = errno ? errno : EIO;
  if (e) {
    set_err(err, errlen,
            "cannot write checkpoint %s: %s (the previous checkpoint, if any, is kept)", path,
            strerror(e));
    remove(tmp);
    free(tmp);
    return -1;
  }
  free(tmp);
  h5out_sync_dir(path);
  return 0;
}

/* ---- reading ------------------------------------------------------------ */

typedef struct section {
  char name[96];
  const unsigned char *data;
  uint64_t len;
} section;

struct ckpt_file {
  unsigned char *buf;
  size_t size;
  section *sec;
  size_t nsec;
  char *case_json, *base_dir;
};

void ckpt_free(ckpt_file *f)
{
  if (!f)
    return;
  free(f->buf);
  free(f->sec);
  free(f->case_json);
  free(f->base_dir);
  free(f);
}

static const section *find(const ckpt_file *f, const char *name)
{
  for (size_t i = 0; i < f->nsec; i++)
    if (strcmp(f->sec[i].name, name) == 0)
      return &f->sec[i];
  return NULL;
}

static char *sec_string(const ckpt_file *f, const char *name)
{
  const section *x = find(f, name);
  const size_t len = x ? (size_t)x->len : 0;
  char *s = malloc(len + 1);
  if (!s)
    return NULL;
  if (len)
    memcpy(s, x->data, len);
  s[len] = '\0';
  return s;
}

static int read_all(const char *path, unsigned char **buf, size_t *size, char *err, size_t errlen)
{
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    set_err(err, errlen, "cannot read checkpoint %s: %s", path, strerror(errno));
    return -1;
  }
  size_t cap = 1 << 20, len = 0;
  unsigned char *b = malloc(cap);
  while (b) {
    if (len == cap) {
      unsigned char *nb = realloc(b, cap * 2);
      if (!nb) {
        free(b);
        b = NULL;
        break;
      }
      b = nb;
      cap *= 2;
    }
    const size_t got = fread(b + len, 1, cap - len, fp);
    len += got;
    if (got == 0)
      break;
  }
  const int bad = ferror(fp);
  fclose(fp);
  if (!b || bad) {
    free(b);
    set_err(err, errlen, b ? "cannot read checkpoint %s: read error" : "%s: out of memory", path);
    return -1;
  }
  *buf = b;
  *size = len;
  return 0;
}

int ckpt_read(const char *path, ckpt_file **out, char *err, size_t errlen)
{
  *out = NULL;
  ckpt_file *f = calloc(1, sizeof *f);
  if (!f) {
    set_err(err, errlen, "out of memory");
    return -1;
  }
  if (read_all(path, &f->buf, &f->size, err, errlen)) {
    ckpt_free(f);
    return -1;
  }
  const size_t head = CKPT_MAGIC_LEN + 2 * sizeof(uint32_t) + sizeof(double);
  uint32_t hdr[2];
  double one;
  if (f->size < head || memcmp(f->buf, CKPT_MAGIC, CKPT_MAGIC_LEN) != 0) {
    set_err(err, errlen, "%s is not a libsphsoil checkpoint", path);
    ckpt_free(f);
    return -1;
  }
  memcpy(hdr, f->buf + CKPT_MAGIC_LEN, sizeof hdr);
  memcpy(&one, f->buf + CKPT_MAGIC_LEN + sizeof hdr, sizeof one);
  if (hdr[0] != CKPT_FORMAT || hdr[1] != CKPT_ORDER || one != 1.0) {
    set_err(err, errlen,
            "checkpoint %s: format %u or byte order of another machine (this library reads "
            "format %u, native order)",
            path, hdr[0], CKPT_FORMAT);
    ckpt_free(f);
    return -1;
  }
  uint64_t hash = 1469598103934665603ull;
  for (size_t i = 0; i < head; i++) {
    hash ^= f->buf[i];
    hash *= 1099511628211ull;
  }
  size_t pos = head, cap = 0;
  int ended = 0;
  while (!ended) {
    uint32_t nl;
    uint64_t len;
    const size_t start = pos;
    if (f->size - pos < sizeof nl)
      break;
    memcpy(&nl, f->buf + pos, sizeof nl);
    pos += sizeof nl;
    if (nl >= sizeof f->sec[0].name || f->size - pos < nl + sizeof len)
      break;
    if (f->nsec == cap) {
      cap = cap ? 2 * cap : 64;
      section *ns = realloc(f->sec, cap * sizeof *ns);
      if (!ns) {
        set_err(err, errlen, "out of memory");
        ckpt_free(f);
        return -1;
      }
      f->sec = ns;
    }
    section *x = &f->sec[f->nsec];
    memcpy(x->name, f->buf + pos, nl);
    x->name[nl] = '\0';
    pos += nl;
    memcpy(&len, f->buf + pos, sizeof len);
    pos += sizeof len;
    if (len > f->size - pos)
      break;
    x->data = f->buf + pos;
    x->len = len;
    pos += (size_t)len;
    f->nsec++;
    if (strcmp(x->name, "end") == 0) {
      uint64_t want;
      if (len != sizeof want)
        break;
      memcpy(&want, x->data, sizeof want);
      if (want != hash) {
        set_err(err, errlen, "checkpoint %s is damaged (its check sum does not match)", path);
        ckpt_free(f);
        return -1;
      }
      ended = 1;
      break;
    }
    for (size_t i = start; i < pos; i++) {
      hash ^= f->buf[i];
      hash *= 1099511628211ull;
    }
  }
  if (!ended) {
    set_err(err, errlen,
            "checkpoint %s is incomplete (%zu bytes, cut short by a crash or a full disk)", path,
            f->size);
    ckpt_free(f);
    return -1;
  }
  f->case_json = sec_string(f, "case");
  f->base_dir = sec_string(f, "base_dir");
  if (!f->case_json || !f->base_dir) {
    set_err(err, errlen, "out of memory");
    ckpt_free(f);
    return -1;
  }
  *out = f;
  return 0;
}

const char *ckpt_case_json(const ckpt_file *f)
{
  return f && f->case_json ? f->case_json : "";
}

const char *ckpt_base_dir(const ckpt_file *f)
{
  return f && f->base_dir ? f->base_dir : "";
}

/* Copy section name (exactly len bytes) to dst.  0 or -1. */
static int take(const ckpt_file *f, const char *name, void *dst, size_t len, char *err,
                size_t errlen)
{
  const section *x = find(f, name);
  if (!x) {
    set_err(err, errlen,
            "the checkpoint has no %s (written by a libsphsoil with other state; it cannot be "
            "continued by this one)",
            name);
    return -1;
  }
  if (x->len != len) {
    set_err(err, errlen, "the checkpoint's %s has %llu bytes, %zu expected", name,
            (unsigned long long)x->len, len);
    return -1;
  }
  if (len)
    memcpy(dst, x->data, len);
  return 0;
}

int ckpt_apply(sphsoil_sim *s, const ckpt_file *f, char *err, size_t errlen)
{
  char name[96];
  size_t n, nframes, ncols;
  if (take(f, "n", &n, sizeof n, err, errlen) ||
      take(f, "out.frames", &nframes, sizeof nframes, err, errlen))
    return -1;
  if (n != s->p.n) {
    set_err(err, errlen, "the checkpoint has %zu particles, the case generates %zu", n, s->p.n);
    return -1;
  }
  for (size_t i = 0; i < NMEMBERS; i++)
    if (members[i].kind == CK_SAVED) {
      snprintf(name, sizeof name, "s.%s", members[i].name);
      if (take(f, name, (char *)s + members[i].offset, members[i].size, err, errlen))
        return -1;
    }
  for (size_t i = 0; i < particles_nfields; i++) {
    const particles_field *pf = &particles_fields[i];
    void *a = particles_array(&s->p, pf);
    snprintf(name, sizeof name, "p.%s", pf->name);
    if (!a) {
      if (find(f, name)) {
        set_err(err, errlen, "the checkpoint has particle field %s, which this case does not use",
                pf->name);
        return -1;
      }
      continue;
    }
    if (take(f, name, a, n * pf->per_particle * pf->elem_size, err, errlen))
      return -1;
  }
  if (take(f, "stages", s->stages, s->cfg->nstages * sizeof *s->stages, err, errlen) ||
      take(f, "series.ncols", &ncols, sizeof ncols, err, errlen))
    return -1;
  if (ncols != s->series.ncols) {
    set_err(err, errlen, "the checkpoint has %zu series, the case %zu", ncols, s->series.ncols);
    return -1;
  }
  const section *sd = find(f, "series.data");
  const size_t row = ncols * sizeof(double);
  if (!sd || !row || sd->len % row) {
    set_err(err, errlen, "the checkpoint's series are damaged");
    return -1;
  }
  const size_t rows = (size_t)(sd->len / row);
  if (rows > s->series.cap_rows) {
    double *d = realloc(s->series.data, rows * row);
    if (!d) {
      set_err(err, errlen, "out of memory for %zu series rows", rows);
      return -1;
    }
    s->series.data = d;
    s->series.cap_rows = rows;
  }
  memcpy(s->series.data, sd->data, rows * row);
  s->series.nrows = rows;
  if (take(f, "inv_id", s->inv_id, n * sizeof *s->inv_id, err, errlen) ||
      take(f, "monitor_point", s->monitor_point, s->cfg->nmonitors * sizeof *s->monitor_point, err,
           errlen) ||
      take(f, "monitor_v0", s->monitor_v0, s->cfg->nmonitors * sizeof *s->monitor_v0, err, errlen))
    return -1;
  /* CK_REBUILT */
  s->nbr.valid = 0;
  if (loads_base_prepare(s)) {
    set_err(err, errlen, "out of memory for the base motion table");
    return -1;
  }
  s->ckpt_from_step = s->step;
  s->ckpt_from_t = s->t;
  s->ckpt_from_frames = nframes;
  return 0;
}
