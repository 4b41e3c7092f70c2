/*
 * case_compile.c -- the effective document of a valid schema walk into a
 * cfg_case (lib/config.h), with the rules that involve several keys:
 * unique names, references between entries, psi <= phi and c_r <= c,
 * simple polygons, increasing record times, ramps and intervals within
 * their stage; then, for the parts of the case that passed, the geometry
 * (empty and overlapping bodies, the periodic domain, domain.bounds) and
 * the stable time step.  An error in a body's shape skips the geometric
 * checks that would only repeat it.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "absorbing.h"
#include "case_int.h"
#include "geometry.h"
#include "models.h"
#include "records.h"
#include "schema.h"

#define DEG2RAD (3.14159265358979323846 / 180.0)

/* ---- reading the effective document (its values are valid; what is
 * absent or invalid reads as the fallback) ---- */

static const cJSON *get(const cJSON *o, const char *key)
{
  return o ? cJSON_GetObjectItemCaseSensitive(o, key) : NULL;
}

static double num(const cJSON *o, const char *key, double dflt)
{
  const cJSON *j = get(o, key);
  return cJSON_IsNumber(j) ? j->valuedouble : dflt;
}

static int has_num(const cJSON *o, const char *key)
{
  return cJSON_IsNumber(get(o, key));
}

static const char *str(const cJSON *o, const char *key)
{
  const cJSON *j = get(o, key);
  return cJSON_IsString(j) ? j->valuestring : NULL;
}

static int boolean(const cJSON *o, const char *key, int dflt)
{
  const cJSON *j = get(o, key);
  return cJSON_IsBool(j) ? cJSON_IsTrue(j) : dflt;
}

static void vec(const cJSON *o, const char *key, double *out, size_t n)
{
  const cJSON *a = get(o, key);
  size_t i;
  for (i = 0; i < n; i++) {
    const cJSON *e = cJSON_IsArray(a) ? cJSON_GetArrayItem(a, (int)i) : NULL;
    out[i] = cJSON_IsNumber(e) ? e->valuedouble : 0.0;
  }
}

/* Enum value by its position in the schema's value list of that path. */
static int enum_of(const cJSON *o, const char *key, const char *pattern, int dflt)
{
  const char *s = str(o, key);
  int idx = schema_find(pattern), r;
  if (!s || idx < 0)
    return dflt;
  r = schema_enum_index(schema_keys(NULL)[idx].values, s);
  return r >= 0 ? r : dflt;
}

/* Points array [[x, y], ...] into a malloc'd 2n array (NULL if empty). */
static double *points_of(case_vctx *v, const cJSON *o, const char *key, size_t *n)
{
  const cJSON *a = get(o, key), *e;
  double *p;
  size_t i = 0;
  *n = 0;
  if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) == 0)
    return NULL;
  p = malloc(2 * (size_t)cJSON_GetArraySize(a) * sizeof *p);
  if (!p) {
    v->nomem = 1;
    return NULL;
  }
  cJSON_ArrayForEach(e, a)
  {
    const cJSON *x = cJSON_GetArrayItem(e, 0), *y = cJSON_GetArrayItem(e, 1);
    p[2 * i] = cJSON_IsNumber(x) ? x->valuedouble : 0.0;
    p[2 * i + 1] = cJSON_IsNumber(y) ? y->valuedouble : 0.0;
    i++;
  }
  *n = i;
  return p;
}

static const cJSON *array_item(const cJSON *arr, size_t i)
{
  const cJSON *e = cJSON_GetArrayItem(arr, (int)i);
  return cJSON_IsObject(e) ? e : NULL;
}

/* ---- compilation ---- */

static void sub_path(char *out, const char *base, const char *key)
{
  case_join_key(out, base, key);
}

/* ---- a material: the common constants, then the model's parse reads its
 * keys through a mat_input on the material's effective object ---- */

typedef struct material_input {
  case_vctx *v;
  const cJSON *m;
  const char *path;
  const mat_model *model;
} material_input;

static int input_number(void *ctx, const char *key, double *x)
{
  const material_input *in = ctx;
  const cJSON *j = get(in->m, key);
  if (!cJSON_IsNumber(j))
    return 0;
  *x = j->valuedouble;
  return 1;
}

/* The position of the value in the values of the model's own entry. */
static int input_choice(void *ctx, const char *key)
{
  const material_input *in = ctx;
  const char *s = str(in->m, key);
  size_t i;
  for (i = 0; s && i < in->model->nkeys; i++)
    if (strcmp(in->model->keys[i].path, key) == 0 && in->model->keys[i].values)
      return schema_enum_index(in->model->keys[i].values, s);
  return -1;
}

static void input_error(void *ctx, const char *key, const char *msg)
{
  const material_input *in = ctx;
  char p[CASE_PATH_LEN];
  sub_path(p, in->path, key);
  case_add_error_str(in->v, p, msg);
}

void case_compile_material(case_vctx *v, const cJSON *m, const char *path, cfg_material *out)
{
  material_input mi;
  mat_input in;

  memset(out, 0, sizeof *out);
  case_copy_name(out->name, str(m, "name"));
  out->model = models_find(str(m, "model"));
  out->density = num(m, "density", 0.0);
  out->young = num(m, "young", 0.0);
  out->poisson = num(m, "poisson", 0.0);
  out->k0 = num(m, "k0", -1.0);
  out->tan_phi = tan(num(m, "friction_angle", 0.0) * DEG2RAD);
  if (!out->model)
    return; /* missing or not a model: reported by the schema walk */
  if (out->model->params_size) {
    out->params = calloc(1, out->model->params_size);
    if (!out->params) {
      v->nomem = 1;
      return;
    }
    out->params_size = out->model->params_size;
  }
  mi.v = v, mi.m = m, mi.path = path, mi.model = out->model;
  in.ctx = &mi, in.number = input_number, in.choice = input_choice, in.error = input_error;
  out->model->parse(out->params, &in);
}

static void compile_lattice(const cJSON *root, cfg_case *cfg)
{
  const cJSON *lat = get(root, "lattice"), *nm = get(root, "numerics");
  const cJSON *dom = get(root, "domain"), *is = get(root, "initial_stress");
  const cJSON *visc = get(nm, "viscosity"), *as = get(nm, "artificial_stress");
  cfg->schema_version = (int)num(root, "schema_version", 0);
  case_copy_name(cfg->name, str(root, "name"));
  cfg->dx = num(lat, "dx", 0.0);
  vec(lat, "offset", cfg->offset, 2);
  cfg->h_over_dx = num(lat, "h_over_dx", 1.5);
  cfg->kernel = (cfg_kernel)enum_of(root, "kernel", "kernel", 0);
  cfg->density = (cfg_density)enum_of(nm, "density", "numerics.density", 0);
  cfg->formulation = (cfg_formulation)enum_of(nm, "formulation", "numerics.formulation", 0);
  cfg->visc_zeta = num(visc, "zeta", 1.0);
  cfg->visc_eta = num(visc, "eta", 1.0);
  cfg->visc_theta = num(visc, "theta", 10.0);
  cfg->art_stress = num(as, "epsilon", 0.0);
  cfg->art_stress_n = num(as, "n", 4.0);
  cfg->gradient_correction = boolean(nm, "gradient_correction", 1);
  /* linear unless asked for (docs/design.md section 2.5) */
  cfg->correction_quadratic = enum_of(nm, "correction_order", "numerics.correction_order", 1) == 0;
  cfg->hourglass = num(nm, "hourglass", 1.0);
  cfg->front_friction = enum_of(nm, "front", "numerics.front", 0) == 1;
  cfg->cfl = num(nm, "cfl", 0.2);
  cfg->dt = num(nm, "dt", 0.0);
  cfg->max_speed_factor = num(nm, "max_speed_factor", 1.0);
  cfg->periodic_x = cJSON_IsArray(get(dom, "periodic_x"));
  vec(dom, "periodic_x", cfg->period, 2);
  cfg->has_bounds = cJSON_IsArray(get(dom, "bounds"));
  vec(dom, "bounds", cfg->bounds, 4);
  const cJSON *ab = get(root, "absorbing_base");
  cfg->absorb.on = cJSON_IsObject(ab);
  cfg->absorb.y = num(ab, "y", 0.0);
  cfg->absorb.density = num(ab, "density", 0.0);
  cfg->absorb.vs = num(ab, "vs", 0.0);
  cfg->absorb.vp = num(ab, "vp", 0.0);
  cfg->initial_stress = (cfg_initial_stress)enum_of(is, "type", "initial_stress.type", 0);
  vec(is, "gravity", cfg->initial_stress_gravity, 2);
  cfg->frames_float32 = boolean(get(root, "output"), "float32", 0);
  cfg->checkpoint_interval = num(get(root, "output"), "checkpoint_interval", 0.0);
  cfg->checkpoint_wall_interval = num(get(root, "output"), "checkpoint_wall_interval", 0.0);
}

static void check_domain(case_vctx *v, const cfg_case *cfg)
{
  if (cfg->correction_quadratic &&
      (cfg->formulation != FORMULATION_CONSISTENT || !cfg->gradient_correction))
    case_add_error(v, "numerics.correction_order",
                   "\"quadratic\" needs numerics.formulation \"consistent\" and "
                   "numerics.gradient_correction true (the momentum equation is its dual)");
  if (cfg->periodic_x && !(cfg->period[1] > cfg->period[0]))
    case_add_error(v, "domain.periodic_x",
                   "must be [xmin, xmax] with xmax > xmin, got [%.10g, %.10g]", cfg->period[0],
                   cfg->period[1]);
  const cfg_absorbing *ab = &cfg->absorb;
  if (ab->on && ab->vs > 0.0 && !(ab->vp * ab->vp > 4.0 / 3.0 * ab->vs * ab->vs))
    case_add_error(v, "absorbing_base.vp",
                   "must exceed vs sqrt(4/3) = %.10g m/s (a Poisson's ratio above -1), got "
                   "%.10g",
                   ab->vs * sqrt(4.0 / 3.0), ab->vp);
  if (cfg->has_bounds && !(cfg->bounds[2] > cfg->bounds[0] && cfg->bounds[3] > cfg->bounds[1]))
    case_add_error(v, "domain.bounds",
                   "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin, got "
                   "[%.10g, %.10g, %.10g, %.10g]",
                   cfg->bounds[0], cfg->bounds[1], cfg->bounds[2], cfg->bounds[3]);
}

static double orient(const double *a, const double *b, const double *c)
{
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int on_segment(const double *a, const double *b, const double *p)
{
  return fmin(a[0], b[0]) <= p[0] && p[0] <= fmax(a[0], b[0]) && fmin(a[1], b[1]) <= p[1] &&
         p[1] <= fmax(a[1], b[1]);
}

static int segments_meet(const double *p1, const double *p2, const double *p3, const double *p4)
{
  double d1 = orient(p3, p4, p1), d2 = orient(p3, p4, p2);
  double d3 = orient(p1, p2, p3), d4 = orient(p1, p2, p4);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return 1;
  if (d1 == 0 && on_segment(p3, p4, p1))
    return 1;
  if (d2 == 0 && on_segment(p3, p4, p2))
    return 1;
  if (d3 == 0 && on_segment(p1, p2, p3))
    return 1;
  if (d4 == 0 && on_segment(p1, p2, p4))
    return 1;
  return 0;
}

/* A simple polygon: no repeated consecutive vertex, no two edges meeting
 * except neighbours at their shared vertex, non-zero area. */
static void check_polygon(case_vctx *v, const double *vt, size_t n, const char *path)
{
  size_t i, j;
  double area = 0.0;
  char p[CASE_PATH_LEN];
  for (i = 0; i < n; i++) {
    size_t prev = (i + n - 1) % n;
    if (vt[2 * i] == vt[2 * prev] && vt[2 * i + 1] == vt[2 * prev + 1]) {
      case_join_index(p, path, i);
      if (i == 0)
        case_add_error(v, p, "the last vertex repeats the first (polygons close by themselves)");
      else
        case_add_error(v, p, "repeats the previous vertex");
      return;
    }
  }
  for (i = 0; i < n; i++) {
    const double *a = vt + 2 * i, *b = vt + 2 * ((i + 1) % n);
    area += a[0] * b[1] - b[0] * a[1];
    for (j = i + 1; j < n; j++) {
      const double *c = vt + 2 * j, *d = vt + 2 * ((j + 1) % n);
      int adjacent = (j == i + 1) || ((j + 1) % n == i);
      if (adjacent) {
        /* neighbours share one vertex; they must not fold back on each other */
        const double *shared = (j == i + 1) ? b : a;
        const double *u = (j == i + 1) ? a : b, *w = (j == i + 1) ? d : c;
        if (orient(shared, u, w) == 0.0 &&
            (u[0] - shared[0]) * (w[0] - shared[0]) + (u[1] - shared[1]) * (w[1] - shared[1]) >
                0.0) {
          case_add_error(v, path,
                         "edges vertices[%zu]-vertices[%zu] and vertices[%zu]-vertices[%zu] "
                         "overlap: the polygon must be simple",
                         i, (i + 1) % n, j, (j + 1) % n);
          return;
        }
        continue;
      }
      if (segments_meet(a, b, c, d)) {
        case_add_error(
            v, path,
            "edges vertices[%zu]-vertices[%zu] and vertices[%zu]-vertices[%zu] intersect: "
            "the polygon must be simple",
            i, (i + 1) % n, j, (j + 1) % n);
        return;
      }
    }
  }
  if (area == 0.0)
    case_add_error(v, path, "the polygon has zero area");
}

static int find_name_in(const cJSON *arr, const char *name, size_t *idx)
{
  size_t i, n = (size_t)cJSON_GetArraySize(arr);
  for (i = 0; i < n; i++) {
    const char *s = str(array_item(arr, i), "name");
    if (s && strcmp(s, name) == 0) {
      *idx = i;
      return 1;
    }
  }
  return 0;
}

/* Names of arr[i] unique: report later duplicates. */
static void check_unique(case_vctx *v, const cJSON *arr, const char *what)
{
  size_t i, j, n = (size_t)cJSON_GetArraySize(arr);
  for (i = 0; i < n; i++) {
    const char *a = str(array_item(arr, i), "name");
    if (!a)
      continue;
    for (j = 0; j < i; j++) {
      const char *b = str(array_item(arr, j), "name");
      if (b && strcmp(a, b) == 0) {
        char p[CASE_PATH_LEN];
        case_pathf(p, "%s[%zu].name", what, i);
        case_add_error(v, p, "duplicate name '%s' (also %s[%zu].name): names must be unique", a,
                       what, j);
        break;
      }
    }
  }
}

static void list_names(case_buf *b, const cJSON *arr)
{
  size_t i, n = (size_t)cJSON_GetArraySize(arr);
  int first = 1;
  for (i = 0; i < n; i++) {
    const char *s = str(array_item(arr, i), "name");
    if (s) {
      case_bprintf(b, "%s'%s'", first ? "" : ", ", s);
      first = 0;
    }
  }
  if (first)
    case_bprintf(b, "none");
}

static void missing_reference(case_vctx *v, const char *path, const char *what, const char *name,
                              const cJSON *arr)
{
  case_buf b = {0};
  case_bprintf(&b, "no %s named '%s' (%ss: ", what, name, what);
  list_names(&b, arr);
  case_bprintf(&b, ")");
  if (b.nomem)
    v->nomem = 1;
  else
    case_add_error_str(v, path, b.s);
  free(b.s);
}

/* The shape of body out at path (bodies[i]); *shape_ok is cleared when it
 * is invalid.  Returns the smallest x of the shape (the clamped end of a
 * plate profile). */
static double compile_shape(case_vctx *v, const cJSON *shape, const char *path, cfg_body *out,
                            int *shape_ok)
{
  char p[CASE_PATH_LEN];
  size_t k;
  double xmin = 0.0;

  out->shape = (cfg_shape_type)enum_of(shape, "type", "bodies[].shape.type", 0);
  case_pathf(p, "%s.shape", path);
  *shape_ok = cJSON_IsObject(shape) && str(shape, "type") && !case_has_error_under(v->c, p);
  switch (out->shape) {
  case SHAPE_RECTANGLE: {
    double lo[2], hi[2];
    vec(shape, "min", lo, 2);
    vec(shape, "max", hi, 2);
    out->rect[0] = lo[0];
    out->rect[1] = lo[1];
    out->rect[2] = hi[0];
    out->rect[3] = hi[1];
    xmin = lo[0];
    if (*shape_ok && !(hi[0] > lo[0] && hi[1] > lo[1])) {
      case_pathf(p, "%s.shape.max", path);
      case_add_error(v, p, "must be > min in x and y: got max [%.10g, %.10g], min [%.10g, %.10g]",
                     hi[0], hi[1], lo[0], lo[1]);
      *shape_ok = 0;
    }
    break;
  }
  case SHAPE_POLYGON:
    out->vert = points_of(v, shape, "vertices", &out->nvert);
    for (k = 0; k < out->nvert; k++)
      xmin = k == 0 ? out->vert[0] : fmin(xmin, out->vert[2 * k]);
    if (*shape_ok) {
      size_t before = v->c->nerrors;
      case_pathf(p, "%s.shape.vertices", path);
      check_polygon(v, out->vert, out->nvert, p);
      if (v->c->nerrors != before)
        *shape_ok = 0;
    }
    break;
  case SHAPE_POINTS:
    out->points = points_of(v, shape, "points", &out->npoints);
    out->particle_volume = num(shape, "volume", 0.0);
    for (k = 0; k < out->npoints; k++)
      xmin = k == 0 ? out->points[0] : fmin(xmin, out->points[2 * k]);
    break;
  }
  return xmin;
}

static void compile_body(case_vctx *v, const cJSON *root, const cJSON *b, size_t ib, cfg_body *out,
                         int *shape_ok)
{
  char path[CASE_PATH_LEN], p[CASE_PATH_LEN];
  const cJSON *motion = get(b, "motion"), *prof = get(b, "initial_velocity_profile");
  const char *mat = str(b, "material");
  size_t im;
  double xmin;

  case_pathf(path, "bodies[%zu]", ib);
  memset(out, 0, sizeof *out);
  out->material = -1;
  case_copy_name(out->name, str(b, "name"));
  if (mat) {
    if (find_name_in(get(root, "materials"), mat, &im))
      out->material = (int)im;
    else {
      sub_path(p, path, "material");
      missing_reference(v, p, "material", mat, get(root, "materials"));
    }
  }
  out->kind = (cfg_kind)enum_of(b, "kind", "bodies[].kind", KIND_SOIL);
  out->constraint = (cfg_constraint)enum_of(b, "constraint", "bodies[].constraint", 0);
  out->wall = (cfg_wall)enum_of(b, "wall", "bodies[].wall", WALL_MATERIAL);
  if (out->kind == KIND_SOIL)
    out->wall = WALL_MATERIAL;
  if (out->wall != WALL_MATERIAL && get(b, "normal")) {
    double nv[2] = {0.0, 0.0};
    vec(b, "normal", nv, 2);
    const double m = hypot(nv[0], nv[1]);
    if (m > 0.0 && isfinite(m)) {
      out->wall_normal[0] = nv[0] / m;
      out->wall_normal[1] = nv[1] / m;
    } else {
      sub_path(p, path, "normal");
      case_add_error(v, p, "a wall's normal must not be [0, 0]");
    }
  }
  if (out->wall == WALL_FRICTION) {
    out->wall_tan_delta = tan(num(b, "delta", 0.0) * DEG2RAD);
    out->wall_adhesion = num(b, "adhesion", 0.0);
  }
  vec(b, "initial_velocity", out->initial_velocity, 2);
  xmin = compile_shape(v, get(b, "shape"), path, out, shape_ok);
  if (cJSON_IsObject(prof)) {
    out->profile = 1;
    out->profile_length = num(prof, "length", 0.0);
    out->profile_k = num(prof, "k", 0.0);
    out->profile_amplitude = num(prof, "amplitude", 0.0);
    out->profile_x0 = xmin;
  }
  if (cJSON_IsObject(motion)) {
    out->motion = (cfg_motion_type)enum_of(motion, "type", "bodies[].motion.type", 0);
    vec(motion, "velocity", out->velocity, 2);
    vec(motion, "amplitude", out->amplitude, 2);
    out->frequency = num(motion, "frequency", 0.0);
    out->phase = num(motion, "phase", 0.0) * DEG2RAD;
    vec(motion, "center", out->center, 2);
    out->omega = num(motion, "omega", 0.0);
  }
}

static char *resolve_file(case_vctx *v, const char *file)
{
  case_buf b = {0};
  if (file[0] == '/' || !v->base_dir || !v->base_dir[0])
    case_bprintf(&b, "%s", file);
  else
    case_bprintf(&b, "%s/%s", v->base_dir, file);
  if (b.nomem) {
    v->nomem = 1;
    free(b.s);
    return NULL;
  }
  return b.s;
}

/* A record read from file (relative to the case's directory) into out;
 * values times factor. */
static void record_from_file(case_vctx *v, const cJSON *rec, const char *path, double factor,
                             cfg_record *out)
{
  char err[CASE_MSG_LEN], p[CASE_PATH_LEN];
  const char *fmt = str(rec, "format");
  rec_format rf = (fmt && strcmp(fmt, "at2") == 0) ? REC_AT2 : REC_TWO_COLUMN;
  char *full = resolve_file(v, str(rec, "file"));
  if (!full)
    return;
  case_pathf(p, "%s.record.file", path);
  if (rec_read_file(full, rf, factor, out, err, sizeof err) != 0)
    case_add_error_str(v, p, err);
  free(full);
}

/* An inline record [[t, a], ...] into out, values times factor; the times
 * must increase. */
static void record_from_points(case_vctx *v, const cJSON *rec, const char *path, double factor,
                               cfg_record *out)
{
  char p[CASE_PATH_LEN];
  size_t n, i, bad;
  double *pts = points_of(v, rec, "points", &n);
  if (!pts)
    return;
  out->t = malloc(n * sizeof(double));
  out->v = malloc(n * sizeof(double));
  if (!out->t || !out->v) {
    free(pts);
    rec_free(out);
    v->nomem = 1;
    return;
  }
  out->n = n;
  for (i = 0; i < n; i++) {
    out->t[i] = pts[2 * i];
    out->v[i] = factor * pts[2 * i + 1];
  }
  free(pts);
  bad = rec_first_nonincreasing(out);
  if (bad) {
    case_pathf(p, "%s.record.points[%zu]", path, bad);
    case_add_error(v, p, "record times must increase: %.10g s after %.10g s", out->t[bad],
                   out->t[bad - 1]);
  }
}

static void compile_accel(case_vctx *v, const cJSON *a, const char *path, int is_base,
                          cfg_accel *out)
{
  const char *pattern = is_base ? "stages[].base_acceleration.type" : "stages[].acceleration.type";
  const cJSON *rec = get(a, "record");
  double scale = num(a, "scale", 1.0), factor;
  const char *units;
  char p[CASE_PATH_LEN];

  memset(out, 0, sizeof *out);
  out->type = (cfg_accel_type)enum_of(a, "type", pattern, ACCEL_NONE);
  out->scale = 1.0;
  out->start = num(a, "start", 0.0);
  /* The correction is for records (their bias drifts); an analytic history
   * is integrated exactly and its drift is the motion: c2 t^2 fits a t^2 / 2
   * of a constant a exactly, and removes a ramp from a sinusoid's. */
  out->baseline_correct =
      is_base ? boolean(a, "baseline_correction", out->type == ACCEL_RECORD) : 0;
  if (out->baseline_correct && out->type != ACCEL_RECORD) {
    case_pathf(p, "%s.baseline_correction", path);
    case_add_error(v, p,
                   "baseline correction is for records only: a %s history is integrated "
                   "exactly, and the correction would remove its true motion; set it false",
                   out->type == ACCEL_CONSTANT ? "constant" : "sinusoid");
  }
  /* The scale is folded into constant and sinusoid histories, so that the
   * cfg scale only ever multiplies records. */
  out->value = num(a, "value", 0.0) * scale;
  out->amplitude = num(a, "amplitude", 0.0) * scale;
  out->frequency = num(a, "frequency", 0.0);
  out->phase = num(a, "phase", 0.0) * DEG2RAD;
  if (out->type != ACCEL_RECORD || !cJSON_IsObject(rec))
    return;
  out->scale = scale;
  units = str(rec, "units");
  factor = (units && strcmp(units, "g") == 0) ? REC_G : 1.0;
  case_pathf(p, "%s.record", path);
  if (case_has_error_under(v->c, p))
    return;
  if (str(rec, "file"))
    record_from_file(v, rec, path, factor, &out->record);
  else
    record_from_points(v, rec, path, factor, &out->record);
}

static void compile_stage(case_vctx *v, const cJSON *s, size_t is, cfg_stage *out)
{
  char path[CASE_PATH_LEN], p[CASE_PATH_LEN];
  const cJSON *damp = get(s, "damping"), *until = get(s, "until"), *outp = get(s, "output");
  case_pathf(path, "stages[%zu]", is);
  memset(out, 0, sizeof *out);
  case_copy_name(out->name, str(s, "name"));
  out->duration = num(s, "duration", 0.0);
  vec(s, "gravity", out->gravity, 2);
  out->ramp = num(s, "ramp", 0.0);
  if (has_num(s, "ramp") && has_num(s, "duration") && out->ramp > out->duration) {
    case_pathf(p, "%s.ramp", path);
    case_add_error(v, p, "must be <= duration (%.10g s), got %.10g", out->duration, out->ramp);
  }
  case_pathf(p, "%s.acceleration", path);
  compile_accel(v, get(s, "acceleration"), p, 0, &out->body_accel);
  case_pathf(p, "%s.base_acceleration", path);
  compile_accel(v, get(s, "base_acceleration"), p, 1, &out->base_accel);
  out->damping = (cfg_damping)enum_of(damp, "type", "stages[].damping.type", 0);
  out->damping_coefficient = num(damp, "coefficient", 0.0);
  out->ke_tolerance = num(until, "kinetic_energy_ratio", 0.0);
  out->min_duration = num(until, "min_duration", 0.0);
  out->reset_displacement = boolean(s, "reset_displacement", 0);
  out->output_interval = num(outp, "frame_interval", 0.0);
  out->series_interval = num(outp, "series_interval", 0.0);
  out->search = enum_of(s, "type", "stages[].type", 0) == 1;
  if (out->search) {
    const cJSON *se = get(s, "search");
    out->search_range[0] = 0.5;
    out->search_range[1] = 4.0;
    vec(se, "range", out->search_range, 2);
    out->search_tol = num(se, "tolerance", 0.01);
    if (!(out->search_range[0] > 0.0 && out->search_range[1] > out->search_range[0])) {
      case_pathf(p, "%s.search.range", path);
      case_add_error(v, p, "must be [lo, hi] with 0 < lo < hi, got [%.10g, %.10g]",
                     out->search_range[0], out->search_range[1]);
    }
    if (!(out->ke_tolerance > 0.0)) {
      case_pathf(p, "%s.until.kinetic_energy_ratio", path);
      case_add_error(v, p,
                     "a strength_reduction stage needs it: a trial fails when the stage reaches "
                     "its duration before the kinetic energy falls below this fraction of its "
                     "peak");
    }
  }

  if (has_num(until, "min_duration") && has_num(s, "duration") &&
      out->min_duration > out->duration) {
    case_pathf(p, "%s.until.min_duration", path);
    case_add_error(v, p, "must be <= duration (%.10g s), got %.10g", out->duration,
                   out->min_duration);
  }
  if (has_num(outp, "frame_interval") && has_num(outp, "series_interval") &&
      out->series_interval > out->output_interval) {
    case_pathf(p, "%s.output.series_interval", path);
    case_add_error(v, p, "must be <= frame_interval (%.10g s), got %.10g", out->output_interval,
                   out->series_interval);
  }
}

static const char *const builtin_series[] = {"time",
                                             "step",
                                             "dt",
                                             "stage",
                                             "kinetic_energy",
                                             "strain_energy",
                                             "external_work",
                                             "boundary_work",
                                             "viscous_dissipation",
                                             "plastic_dissipation",
                                             "damping_dissipation",
                                             "energy_error"};

static void compile_monitor(case_vctx *v, const cJSON *root, const cJSON *m, size_t imon,
                            cfg_monitor *out)
{
  char path[CASE_PATH_LEN], p[CASE_PATH_LEN];
  const char *body = str(m, "body"), *comp = str(m, "component");
  size_t ib, k;
  case_pathf(path, "monitors[%zu]", imon);
  memset(out, 0, sizeof *out);
  case_copy_name(out->name, str(m, "name"));
  for (k = 0; k < sizeof builtin_series / sizeof builtin_series[0]; k++)
    if (strcmp(out->name, builtin_series[k]) == 0) {
      sub_path(p, path, "name");
      case_add_error(v, p, "'%s' is a built-in series name; choose another", out->name);
    }
  out->type = (cfg_monitor_type)enum_of(m, "type", "monitors[].type", 0);
  out->body = -1;
  if (body) {
    if (find_name_in(get(root, "bodies"), body, &ib))
      out->body = (int)ib;
    else {
      sub_path(p, path, "body");
      missing_reference(v, p, "body", body, get(root, "bodies"));
    }
  }
  out->component = comp && strcmp(comp, "y") == 0 ? 1 : 0;
  vec(m, "point", out->point, 2);
  out->scale = num(m, "scale", 1.0);
  out->width = num(m, "width", 1.0);
  /* direction +x|-x|+y|-y, in the schema's order */
  const int dir = enum_of(m, "direction", "monitors[].direction", 0);
  out->axis = dir / 2;
  out->sign = dir % 2 ? -1 : 1;
  out->fraction = num(m, "fraction", 0.99);
  out->station = num(m, "x", 0.0);
  out->base = num(m, "base", 0.0);
}

double case_estimate_dt(const cfg_case *cfg)
{
  double cmax = 0.0;
  size_t i;
  if (cfg->dt > 0.0)
    return cfg->dt;
  for (i = 0; i < cfg->nmaterials; i++)
    cmax = fmax(cmax, cfg_wave_speed(&cfg->materials[i]));
  if (!(cmax > 0.0))
    return 0.0;
  return cfg->cfl * cfg_smoothing_length(cfg) / cmax;
}

/* The period of a periodic domain: at least 3 support radii, and a whole
 * number of lattice spacings (otherwise the lattice does not continue
 * across the seam: a gap or a squeeze of particles there). */
static void check_period(case_vctx *v, const cfg_case *cfg)
{
  const double support = 2.0 * cfg_smoothing_length(cfg);
  const double period = cfg->period[1] - cfg->period[0];
  const double cells = period / cfg->dx;
  if (period < 3.0 * support)
    case_add_error(v, "domain.periodic_x",
                   "the period %.10g m must be >= 3 support radii (3 x 2h = %.10g m)", period,
                   3.0 * support);
  if (fabs(cells - floor(cells + 0.5)) > 1e-6 * fmax(1.0, cells))
    case_add_error(v, "domain.periodic_x",
                   "the period %.10g m must be a whole number of lattice spacings (dx = %.10g m, "
                   "period / dx = %.10g)",
                   period, cfg->dx, cells);
}

/* Every body whose shape is valid holds at least one lattice node and not
 * too many; 1 when all bodies can be filled. */
static int check_body_nodes(case_vctx *v, const cfg_case *cfg, const int *shape_ok)
{
  size_t ib;
  int all_ok = !case_has_error_under(v->c, "lattice") && cfg->nbodies > 0;
  char p[CASE_PATH_LEN];
  for (ib = 0; ib < cfg->nbodies; ib++) {
    size_t n;
    if (!shape_ok[ib] || case_has_error_under(v->c, "lattice")) {
      all_ok = 0;
      continue;
    }
    n = geom_count_body(cfg, ib);
    case_pathf(p, "bodies[%zu].shape", ib);
    if (n == SIZE_MAX) {
      case_add_error(v, p, "body '%s' needs more than %d lattice nodes at dx = %.10g m",
                     cfg->bodies[ib].name, GEOM_MAX_NODES, cfg->dx);
      all_ok = 0;
    } else if (n == 0) {
      case_add_error(v, p,
                     "empty geometry: body '%s' holds no lattice node (dx = %.10g m, offset "
                     "[%.10g, %.10g]); enlarge it or move the lattice offset",
                     cfg->bodies[ib].name, cfg->dx, cfg->offset[0], cfg->offset[1]);
      all_ok = 0;
    }
  }
  return all_ok;
}

/* The particles of g lie in the periodic domain and in domain.bounds; one
 * error per body and rule. */
static void check_inside(case_vctx *v, const cfg_case *cfg, const geom_particles *g)
{
  size_t k;
  int reported_body = -1;
  char p[CASE_PATH_LEN];
  if (cfg->periodic_x)
    for (k = 0; k < g->n; k++) {
      double x = g->pos[2 * k];
      if ((x < cfg->period[0] || x >= cfg->period[1]) && g->body[k] != reported_body) {
        reported_body = g->body[k];
        case_pathf(p, "bodies[%d]", g->body[k]);
        case_add_error(v, p,
                       "body '%s': particle at (%.10g, %.10g) lies outside the periodic domain "
                       "[%.10g, %.10g)",
                       cfg->bodies[g->body[k]].name, x, g->pos[2 * k + 1], cfg->period[0],
                       cfg->period[1]);
      }
    }
  reported_body = -1;
  if (cfg->has_bounds)
    for (k = 0; k < g->n; k++) {
      double x = g->pos[2 * k], y = g->pos[2 * k + 1];
      if ((x < cfg->bounds[0] || x > cfg->bounds[2] || y < cfg->bounds[1] || y > cfg->bounds[3]) &&
          g->body[k] != reported_body) {
        reported_body = g->body[k];
        case_pathf(p, "bodies[%d]", g->body[k]);
        case_add_error(v, p, "body '%s': particle at (%.10g, %.10g) lies outside domain.bounds",
                       cfg->bodies[g->body[k]].name, x, y);
      }
    }
}

/* The compliant base: no particle below its line, and a base row of soil
 * particles (absorbing.h) to carry it. */
static void check_absorbing(case_vctx *v, const cfg_case *cfg, const geom_particles *g)
{
  const cfg_absorbing *ab = &cfg->absorb;
  size_t k, nrow = 0;
  int reported_body = -1;
  char p[CASE_PATH_LEN];
  for (k = 0; k < g->n; k++) {
    const double y = g->pos[2 * k + 1];
    if (y <= ab->y && g->body[k] != reported_body) {
      reported_body = g->body[k];
      case_pathf(p, "bodies[%d]", g->body[k]);
      case_add_error(v, p,
                     "body '%s': particle at (%.10g, %.10g) lies on or below the compliant base "
                     "(absorbing_base.y = %.10g m): the half-space below is not modelled",
                     cfg->bodies[g->body[k]].name, g->pos[2 * k], y, ab->y);
    }
    nrow += cfg->bodies[g->body[k]].kind == KIND_SOIL && absorb_in_base_row(ab, y, g->volume[k]);
  }
  if (nrow == 0)
    case_add_error(v, "absorbing_base.y",
                   "no soil particle lies in the row just above the base line %.10g m (y - "
                   "dx/2 within dx/2 of it): the base acts on that row",
                   ab->y);
}

/* No two particles of different bodies closer than dx / 2. */
static void check_overlap(case_vctx *v, const cfg_case *cfg, const geom_particles *g)
{
  size_t a = 0, b = 0;
  char p[CASE_PATH_LEN];
  int r = geom_find_overlap(cfg, g, &a, &b);
  if (r < 0) {
    v->nomem = 1;
  } else if (r == 1) {
    int ba = g->body[a], bb = g->body[b];
    case_pathf(p, "bodies[%d]", bb);
    case_add_error(v, p,
                   "body '%s' overlaps body '%s' (bodies[%d]): particles at (%.10g, %.10g) and "
                   "(%.10g, %.10g) are closer than dx / 2 = %.10g m",
                   cfg->bodies[bb].name, cfg->bodies[ba].name, ba, g->pos[2 * b], g->pos[2 * b + 1],
                   g->pos[2 * a], g->pos[2 * a + 1], 0.5 * cfg->dx);
  }
}

/* Geometry checks; sets *count to the particles when every body could be
 * filled. */
static void check_geometry(case_vctx *v, const cfg_case *cfg, const int *shape_ok, size_t *count)
{
  const int domain_ok = !case_has_error_under(v->c, "domain");
  geom_particles g;

  *count = 0;
  if (cfg->periodic_x && domain_ok && !case_has_error_under(v->c, "lattice"))
    check_period(v, cfg);
  if (!check_body_nodes(v, cfg, shape_ok))
    return;
  if (geom_fill(cfg, 0, &g, NULL, 0) != 0) {
    v->nomem = 1;
    return;
  }
  *count = g.n;
  if (domain_ok)
    check_inside(v, cfg, &g);
  check_overlap(v, cfg, &g);
  if (cfg->absorb.on)
    check_absorbing(v, cfg, &g);
  geom_free(&g);
}

static void check_dt(case_vctx *v, const cfg_case *cfg)
{
  double limit;
  if (!(cfg->dt > 0.0) || case_has_error_under(v->c, "materials") ||
      case_has_error_under(v->c, "lattice") || case_has_error_under(v->c, "numerics") ||
      cfg->nmaterials == 0)
    return;
  limit = cfg_stable_dt(cfg);
  if (cfg->dt > limit) {
    double cmax = 0.0;
    size_t i;
    for (i = 0; i < cfg->nmaterials; i++)
      cmax = fmax(cmax, cfg_wave_speed(&cfg->materials[i]));
    case_add_error(v, "numerics.dt",
                   "must be <= the stable limit %.6g s (%.2g h / c_max with h = %.6g m, c_max = "
                   "%.6g m/s), got %.6g s",
                   limit, CFG_CFL_MAX, cfg_smoothing_length(cfg), cmax, cfg->dt);
  }
}

/* ---- the arrays of a case: names unique, then each entry ---- */

/* n entries of size bytes for the array arr (0 when it is empty or not an
 * array); -1 when out of memory. */
static int alloc_entries(const cJSON *arr, size_t size, void **out, size_t *n)
{
  *n = cJSON_IsArray(arr) ? (size_t)cJSON_GetArraySize(arr) : 0;
  *out = NULL;
  if (*n == 0)
    return 0;
  *out = calloc(*n, size);
  return *out ? 0 : -1;
}

static int compile_materials(case_vctx *v, const cJSON *root, cfg_case *cfg)
{
  const cJSON *mats = get(root, "materials");
  void *mem;
  size_t i, n;
  check_unique(v, mats, "materials");
  if (alloc_entries(mats, sizeof *cfg->materials, &mem, &n) != 0)
    return -1;
  cfg->materials = mem;
  cfg->nmaterials = n;
  for (i = 0; i < n; i++) {
    char p[CASE_PATH_LEN];
    case_pathf(p, "materials[%zu]", i);
    case_compile_material(v, array_item(mats, i), p, &cfg->materials[i]);
  }
  return 0;
}

/* The bodies; shape_ok[i] (allocated here) says whether body i's shape
 * passed, for the geometry checks. */
static int compile_bodies(case_vctx *v, const cJSON *root, cfg_case *cfg, int **shape_ok)
{
  const cJSON *bodies = get(root, "bodies");
  void *mem;
  size_t i, n;
  check_unique(v, bodies, "bodies");
  if (alloc_entries(bodies, sizeof *cfg->bodies, &mem, &n) != 0)
    return -1;
  cfg->bodies = mem;
  if (n && !(*shape_ok = calloc(n, sizeof **shape_ok)))
    return -1;
  cfg->nbodies = n;
  for (i = 0; i < n; i++) {
    const cJSON *b = array_item(bodies, i);
    if (b)
      compile_body(v, root, b, i, &cfg->bodies[i], &(*shape_ok)[i]);
    else
      cfg->bodies[i].material = -1;
  }
  return 0;
}

static int compile_stages(case_vctx *v, const cJSON *root, cfg_case *cfg)
{
  const cJSON *stages = get(root, "stages");
  void *mem;
  size_t i, n;
  check_unique(v, stages, "stages");
  if (alloc_entries(stages, sizeof *cfg->stages, &mem, &n) != 0)
    return -1;
  cfg->stages = mem;
  cfg->nstages = n;
  int first_search = -1;
  for (i = 0; i < n; i++) {
    compile_stage(v, array_item(stages, i), i, &cfg->stages[i]);
    if (!cfg->stages[i].search)
      continue;
    char p[CASE_PATH_LEN];
    case_pathf(p, "stages[%zu].type", i);
    if (first_search >= 0)
      case_add_error(v, p, "only one strength_reduction stage per case (stages[%d] is one)",
                     first_search);
    else
      first_search = (int)i;
  }
  if (first_search >= 0) {
    /* something to reduce: a material with cohesion and friction_angle */
    const cJSON *mats = get(root, "materials");
    size_t k, nm = cJSON_IsArray(mats) ? (size_t)cJSON_GetArraySize(mats) : 0, nstr = 0;
    for (k = 0; k < nm; k++)
      nstr += has_num(array_item(mats, k), "cohesion") &&
              has_num(array_item(mats, k), "friction_angle");
    if (nstr == 0) {
      char p[CASE_PATH_LEN];
      case_pathf(p, "stages[%d].type", first_search);
      case_add_error(v, p,
                     "strength_reduction: no material has a strength (cohesion, "
                     "friction_angle) to reduce");
    }
  }
  return 0;
}

/* The walls' ghost stresses (lib/walls.c) are the dual of the linear
 * correction only: the quadratic one has no wall term. */
static void check_walls_quadratic(case_vctx *v, const cfg_case *cfg)
{
  if (!cfg->correction_quadratic)
    return;
  for (size_t k = 0; k < cfg->nbodies; k++)
    if (cfg->bodies[k].wall != WALL_MATERIAL) {
      char p[CASE_PATH_LEN];
      case_pathf(p, "bodies[%zu].wall", k);
      case_add_error(v, p,
                     "a wall (no_slip, free_slip, friction) needs numerics.correction_order "
                     "\"linear\": the walls' ghost stresses are the dual of the linear "
                     "correction only");
    }
}

static int compile_monitors(case_vctx *v, const cJSON *root, cfg_case *cfg)
{
  const cJSON *mons = get(root, "monitors");
  void *mem;
  size_t i, n;
  size_t nwall = 0, k;
  check_unique(v, mons, "monitors");
  for (k = 0; k < cfg->nbodies; k++)
    nwall += cfg->bodies[k].wall != WALL_MATERIAL;
  n = cJSON_IsArray(mons) ? (size_t)cJSON_GetArraySize(mons) : 0;
  const size_t nbase = cfg->absorb.on ? 3 : 0; /* the compliant base's series */
  mem = n + 2 * nwall + nbase ? calloc(n + 2 * nwall + nbase, sizeof *cfg->monitors) : NULL;
  if (n + 2 * nwall + nbase && !mem)
    return -1;
  cfg->monitors = mem;
  cfg->nmonitors = n;
  for (i = 0; i < n; i++)
    compile_monitor(v, root, array_item(mons, i), i, &cfg->monitors[i]);
  /* every wall body's reaction, both components, in N/m (after the
   * case's own monitors, whose names they must not take) */
  for (k = 0; k < cfg->nbodies; k++) {
    const cfg_body *b = &cfg->bodies[k];
    if (b->wall == WALL_MATERIAL)
      continue;
    for (int c = 0; c < 2; c++) {
      cfg_monitor *m = &cfg->monitors[cfg->nmonitors];
      char nm[CFG_NAME_MAX + 16];
      snprintf(nm, sizeof nm, "%s_reaction_%c", b->name, c ? 'y' : 'x');
      if (c == 0 && strlen(nm) >= CFG_NAME_MAX) {
        char p[CASE_PATH_LEN];
        case_pathf(p, "bodies[%zu].name", k);
        case_add_error(v, p,
                       "a wall body's name must have at most %d characters (its reaction "
                       "series is <name>_reaction_x)",
                       CFG_NAME_MAX - 1 - 11);
      }
      for (i = 0; i < n; i++)
        if (strcmp(cfg->monitors[i].name, nm) == 0) {
          char p[CASE_PATH_LEN];
          case_pathf(p, "monitors[%zu].name", i);
          case_add_error(v, p,
                         "'%s' is the reaction series of wall body '%s' (recorded for every "
                         "wall); choose another name",
                         nm, b->name);
        }
      case_copy_name(m->name, nm);
      m->type = MONITOR_REACTION;
      m->body = (int)k;
      m->component = c;
      m->scale = 1.0;
      m->width = 1.0;
      cfg->nmonitors++;
    }
  }
  /* the compliant base: its input velocity and its force on the soil */
  static const char *const base_series[] = {"base_input_velocity", "base_force_x", "base_force_y"};
  for (k = 0; k < nbase; k++) {
    for (i = 0; i < n; i++)
      if (strcmp(cfg->monitors[i].name, base_series[k]) == 0) {
        char p[CASE_PATH_LEN];
        case_pathf(p, "monitors[%zu].name", i);
        case_add_error(v, p,
                       "'%s' is a series of the compliant base (recorded with absorbing_base); "
                       "choose another name",
                       base_series[k]);
      }
    cfg_monitor *m = &cfg->monitors[cfg->nmonitors++];
    case_copy_name(m->name, base_series[k]);
    m->type = k == 0 ? MONITOR_BASE_INPUT : MONITOR_BASE_FORCE;
    m->body = -1;
    m->component = k == 2;
    m->scale = 1.0;
    m->width = 1.0;
  }
  return 0;
}

/* The interfaces between soil bodies (docs/design.md section 2.11). */
static void compile_interfaces(case_vctx *v, const cJSON *root, cfg_case *cfg)
{
  const cJSON *arr = get(root, "interfaces");
  const size_t n = cJSON_IsArray(arr) ? (size_t)cJSON_GetArraySize(arr) : 0;
  char path[CASE_PATH_LEN], p[CASE_PATH_LEN];
  if (n > CFG_MAX_INTERFACES) {
    case_add_error(v, "interfaces", "at most %d interfaces", CFG_MAX_INTERFACES);
    return;
  }
  cfg->ninterfaces = n;
  for (size_t i = 0; i < n; i++) {
    const cJSON *e = array_item(arr, i);
    cfg_interface *out = &cfg->interfaces[i];
    const char *key[2] = {"body", "on"};
    int idx[2] = {-1, -1};
    case_pathf(path, "interfaces[%zu]", i);
    for (int k = 0; k < 2; k++) {
      const char *name = str(e, key[k]);
      size_t ib;
      sub_path(p, path, key[k]);
      if (!name)
        continue;
      if (!find_name_in(get(root, "bodies"), name, &ib)) {
        missing_reference(v, p, "body", name, get(root, "bodies"));
        continue;
      }
      idx[k] = (int)ib;
      if (ib < cfg->nbodies && cfg->bodies[ib].kind != KIND_SOIL)
        case_add_error(v, p, "'%s' is not a soil body: an interface joins two soil bodies", name);
    }
    if (idx[0] >= 0 && idx[0] == idx[1]) {
      sub_path(p, path, "on");
      case_add_error(v, p, "an interface joins two different bodies");
    }
    for (size_t j = 0; j < i; j++) {
      const cfg_interface *o = &cfg->interfaces[j];
      if ((o->body == idx[0] && o->on == idx[1]) || (o->body == idx[1] && o->on == idx[0]))
        case_add_error(v, path, "the two bodies already have an interface (interfaces[%zu])", j);
    }
    out->body = idx[0];
    out->on = idx[1];
    out->friction = enum_of(e, "type", "interfaces[].type", 1);
    out->tan_delta = tan(num(e, "delta", 0.0) * DEG2RAD);
    out->adhesion = num(e, "adhesion", 0.0);
    out->normal_lag = num(e, "normal_lag", 0.01);
  }
}

cfg_case *case_compile(case_vctx *v, const cJSON *root, size_t *count)
{
  cfg_case *cfg = calloc(1, sizeof *cfg);
  int *shape_ok = NULL;
  *count = 0;
  if (!cfg) {
    v->nomem = 1;
    return NULL;
  }
  compile_lattice(root, cfg);
  cfg->description = case_strdup(str(root, "description") ? str(root, "description") : "");
  if (!cfg->description)
    v->nomem = 1;
  check_domain(v, cfg);
  if (compile_materials(v, root, cfg) != 0 || compile_bodies(v, root, cfg, &shape_ok) != 0 ||
      compile_stages(v, root, cfg) != 0 || compile_monitors(v, root, cfg) != 0) {
    v->nomem = 1;
    free(shape_ok);
    return cfg;
  }
  compile_interfaces(v, root, cfg);
  if (!v->nomem)
    check_geometry(v, cfg, shape_ok, count);
  check_walls_quadratic(v, cfg);
  check_dt(v, cfg);
  free(shape_ok);
  return cfg;
}
