/*
 * schema.c -- the case schema table (schema_version 1) and its Markdown
 * reference.  See schema.h for what an entry means.  The enum value lists
 * are in the order of the cfg_* enums of lib/config.h: lib/case_compile.c maps a
 * value to its position in the list.  The table is base_keys with the keys
 * of the registered constitutive models (lib/models.c) after the common
 * material keys, each allowed only for the models that have it, and
 * materials[].model lists the models in registry order.
 */
#include "schema.h"

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "models.h"
#include "schema_table.h"
#include "sphsoil.h"

#define NOT_NONE "type=constant|sinusoid|record"

/* clang-format off */
/* A horizontal acceleration history; used twice, for the body force and
 * the base motion. */
#define ACCEL_KEYS(P, WHAT)                                                                    \
  {P, T(OBJECT), DEF("{}"), .help = WHAT " (x positive to the right)."},                     \
  {P ".type", T(ENUM), DEF("\"none\""), .values = "none|constant|sinusoid|record",           \
   .help = "History: none, constant value, sinusoid or ground-motion record."},               \
  {P ".value", T(NUMBER), REQ, .when = "type=constant", .units = "m/s^2",                     \
   .help = "Constant acceleration.  The paper's \"1 G to the left\" is -9.81."},               \
  {P ".amplitude", T(NUMBER), REQ, .when = "type=sinusoid", .units = "m/s^2",                 \
   .help = "a = amplitude sin(2 pi frequency (t - start) + phase)."},                         \
  {P ".frequency", T(NUMBER), REQ, GT(0), .when = "type=sinusoid", .units = "Hz",             \
   .help = "Frequency of the sinusoid."},                                                     \
  {P ".phase", T(NUMBER), DEF("0"), .when = "type=sinusoid", .units = "deg",                  \
   .help = "Phase of the sinusoid."},                                                         \
  {P ".record", T(OBJECT), REQ, .when = "type=record",                                        \
   .help = "Ground-motion record: inline points or a file; interpolated linearly, 0 "         \
           "outside its time span."},                                                         \
  {P ".record.file", T(STRING), OPT,                                                          \
   .help = "Record file, relative to the directory of the case file."},                      \
  {P ".record.points", T(POINTS), REQ, .len = 2, .when = "!file", .units = "s, m/s^2",        \
   .help = "Inline record [[t, a], ...], times increasing (only without file)."},             \
  {P ".record.format", T(ENUM), DEF("\"two_column\""), .values = "two_column|at2",            \
   .when = "file",                                                                            \
   .help = "two_column: lines \"time acceleration\" ('#' comments, whitespace or comma "      \
           "separated); at2: PEER NGA .AT2 (4 header lines with NPTS and DT, values in g)."}, \
  {P ".record.units", T(ENUM), DEF("\"m/s2\""), .values = "m/s2|g", .when = "!file",          \
   .help = "Units of the acceleration values (g = 9.80665 m/s^2)."},                          \
  {P ".record.units", T(ENUM), DEF("\"m/s2\""), .values = "m/s2|g",                           \
   .when = "format=two_column", .help = "Units of the acceleration values."},                 \
  {P ".record.units", T(ENUM), DEF("\"g\""), .values = "m/s2|g", .when = "format=at2",        \
   .help = "Units of the acceleration values (AT2 files are in g)."},                         \
  {P ".start", T(NUMBER), DEF("0"), GE(0), .when = NOT_NONE, .units = "s",                    \
   .help = "Stage-local time at which the history begins."},                                  \
  {P ".scale", T(NUMBER), DEF("1"), .when = NOT_NONE,                                         \
   .help = "Factor on the whole history."}

static const schema_key base_keys[] = {
    /* ---- top level ---- */
    {"schema_version", T(INTEGER), REQ, GE(SPHSOIL_SCHEMA_VERSION), LE(SPHSOIL_SCHEMA_VERSION),
     .help = "Version of the case format; this library reads 1."},
    {"name", T(NAME), DEF("\"case\""),
     .help = "Case name: 1 to 63 characters from A-Z a-z 0-9 _ . -"},
    {"description", T(STRING), DEF("\"\""),
     .help = "What the case is and its reference solution."},

    /* ---- lattice ---- */
    {"lattice", T(OBJECT), REQ,
     .help = "Particles of rectangle and polygon bodies sit on the nodes offset + (i, j) dx; "
             "a body is the region its material occupies, each node the centre of a dx x dx "
             "cell.  A node on a body's boundary belongs to it on its lower and left edges "
             "only."},
    {"lattice.dx", T(NUMBER), REQ, GT(0), .units = "m", .help = "Particle spacing."},
    {"lattice.offset", VEC(2), DEF("[0, 0]"), .units = "m", .help = "One lattice node."},
    {"lattice.h_over_dx", T(NUMBER), DEF("1.5"), GE(1.0), LE(3.0),
     .help = "Smoothing length h / dx; the support radius is 2 h (paper: 3 dx)."},

    {"kernel", T(ENUM), DEF("\"cubic_spline\""), .values = "cubic_spline|wendland_c2",
     .help = "Smoothing kernel (cubic spline: paper eq. (14)-(16))."},

    /* ---- numerics ---- */
    {"numerics", T(OBJECT), DEF("{}"), .help = "Numerical method."},
    {"numerics.density", T(ENUM), DEF("\"summation\""), .values = "summation|continuity",
     .help = "summation: rho = m / (V0 det F) (consistent formulation; right at free "
             "surfaces), rho = sum m W (paper formulation, eq. (26)); continuity: drho/dt from "
             "the velocity divergence (free surfaces keep their density)."},
    {"numerics.formulation", T(ENUM), DEF("\"consistent\""), .values = "consistent|paper",
     .help = "consistent: the momentum equation is the energy dual of the corrected velocity "
             "gradient (Bonet & Lok 1999), particle volumes V0 det F (summation density then "
             "m / V, right at free surfaces too), hourglass damping only on approaching "
             "pairs; paper: eq. (25) and (26) as printed, today's results bit for bit."},
    {"numerics.viscosity", T(OBJECT), DEF("{}"),
     .help = "Monaghan artificial viscosity, paper eq. (28)-(32)."},
    {"numerics.viscosity.zeta", T(NUMBER), DEF("1.0"), GE(0),
     .help = "Linear coefficient (paper: 1)."},
    {"numerics.viscosity.eta", T(NUMBER), DEF("1.0"), GE(0),
     .help = "Quadratic coefficient (paper: 1)."},
    {"numerics.viscosity.theta", T(NUMBER), DEF("10.0"), GT(0),
     .help = "Singularity parameter, mu = h v.x / (r^2 + theta h^2) (paper: 10; usual 0.01)."},
    {"numerics.artificial_stress", T(OBJECT), DEF("{}"),
     .help = "Artificial stress against the tensile instability (Gray, Monaghan & Swift "
             "2001)."},
    {"numerics.artificial_stress.epsilon", T(NUMBER), DEF("0"), GE(0),
     .help = "Strength; 0 turns it off (typical 0.2)."},
    {"numerics.artificial_stress.n", T(NUMBER), DEF("4"), GT(0),
     .help = "Exponent n of f = W(r) / W(dx)."},
    {"numerics.hourglass", T(NUMBER), DEF("1.0"), GE(0),
     .help = "Damping of particle-scale (zero-energy) modes: Monaghan's linear viscosity, "
             "coefficient hourglass, with theta = 0.01, applied only to the part of each "
             "pair's relative velocity that the velocity gradient does not explain, so "
             "uniform deformation and rigid motion are not damped; 0 turns it off."},
    {"numerics.gradient_correction", T(BOOL), DEF("true"),
     .help = "Corrected velocity gradient, L = L_SPH M^-1 (Bonet & Lok 1999): exact for "
             "linear velocity fields, also at free surfaces; false: the paper's eq. (22)."},
    {"numerics.correction_order", T(ENUM), DEF("\"linear\""), .values = "quadratic|linear",
     .help = "linear: the correction matrix alone (exact for linear fields); quadratic: the "
             "gradient is the least-squares fit of a quadratic velocity field over the "
             "neighbours (exact for quadratic fields, so the one-sided neighbourhoods of free "
             "surfaces do not soften bending), the momentum equation its dual; it needs the "
             "consistent formulation and the correction.  Not the default: it diffuses shear "
             "bands and slows the settling of a coarse slope (docs/design.md section 2.5)."},
    {"numerics.front", T(ENUM), DEF("\"none\""), .values = "none|friction",
     .help = "friction: a soil particle whose correction matrix cannot be inverted (det <= "
             "0.25: it has lost its support, the tip of a run-out front, a fragment) meets "
             "its supported neighbours as a Coulomb contact: the tangential part of their "
             "pair forces on it is replaced by a friction of at most tan(friction_angle) of "
             "its material times its normal push, against their mean velocity (the reaction "
             "shared among them); none: the SPH forces alone (docs/design.md section 2.10)."},
    {"numerics.cfl", T(NUMBER), DEF("0.2"), GT(0), LE(0.5),
     .help = "Courant number C of dt = C h / max(c + \\|v\\|)."},
    {"numerics.dt", T(NUMBER), OPT, GT(0), .units = "s",
     .help = "Fixed time step; absent: from the CFL condition.  Must not exceed "
             "0.5 h / (largest P-wave speed)."},
    {"numerics.max_speed_factor", T(NUMBER), DEF("1.0"), GT(0),
     .help = "A particle faster than this times the largest P-wave speed stops the run "
             "(blow-up)."},

    /* ---- domain ---- */
    {"domain", T(OBJECT), DEF("{}"), .help = "Domain of the particles."},
    {"domain.periodic_x", VEC(2), OPT, .units = "m",
     .help = "[xmin, xmax]: periodic in x.  The period must be a whole number of lattice "
             "spacings, at least 3 support radii (6 h), and hold every particle."},
    {"domain.bounds", VEC(4), OPT, .units = "m",
     .help = "[xmin, ymin, xmax, ymax]: a particle leaving it stops the run."},

    /* ---- compliant base ---- */
    {"absorbing_base", T(OBJECT), OPT,
     .help = "A compliant base (docs/design.md section 2.21): the soil rests on an elastic "
             "half-space below the line y, represented by viscous dashpots (Lysmer & "
             "Kuhlemeyer 1969) on the lowest row of soil particles (initial y - dx/2 within "
             "dx/2 of the line), tractions -density vp v_y and density vs (v_out - v_x), "
             "plus the weight of each particle's column (static reaction).  The stages' "
             "base_acceleration is then the outcropping motion of the half-space (v_out, "
             "twice the incident wave), not a motion of the fixed particles, which stay at "
             "rest.  Absent: the rigid base of fixed particles."},
    {"absorbing_base.y", T(NUMBER), REQ, .units = "m",
     .help = "Elevation of the base line; no soil particle may lie below it."},
    {"absorbing_base.density", T(NUMBER), REQ, GT(0), .units = "kg/m^3",
     .help = "Density of the half-space (bedrock)."},
    {"absorbing_base.vs", T(NUMBER), REQ, GT(0), .units = "m/s",
     .help = "S-wave speed of the half-space."},
    {"absorbing_base.vp", T(NUMBER), REQ, GT(0), .units = "m/s",
     .help = "P-wave speed of the half-space; more than vs sqrt(4/3) (Poisson's ratio above "
             "-1: vp^2 = vs^2 2 (1 - nu) / (1 - 2 nu))."},

    /* ---- initial stress ---- */
    {"initial_stress", T(OBJECT), DEF("{}"), .help = "Initial stresses of the soil."},
    {"initial_stress.type", T(ENUM), DEF("\"none\""), .values = "none|k0",
     .help = "none: stress free; k0: sigma_v from the weight of the material above, "
             "sigma_h = K0 sigma_v."},
    {"initial_stress.gravity", VEC(2), DEF("[0, -9.81]"), .when = "type=k0", .units = "m/s^2",
     .help = "Gravity used for the K0 stresses."},

    /* ---- materials ---- */
    {"materials", T(ARRAY), REQ, .len = 1, .help = "Materials (at least one)."},
    {"materials[].name", T(NAME), REQ, .help = "Unique name, used by bodies[].material."},
    {"materials[].model", T(ENUM), REQ, .values = NULL /* the registered models */,
     .help = "Constitutive model."},
    {"materials[].density", T(NUMBER), REQ, GT(0), .units = "kg/m^3",
     .help = "Initial density."},
    {"materials[].young", T(NUMBER), REQ, GT(0), .units = "Pa", .help = "Young's modulus E."},
    {"materials[].poisson", T(NUMBER), REQ, GT(0), LT(0.5), .help = "Poisson's ratio nu."},
    {"materials[].k0", T(NUMBER), OPT, GT(0),
     .help = "Earth pressure coefficient for K0 initial stresses; absent: nu / (1 - nu)."},
    /* the keys of the registered models follow here (table_build) */

    /* ---- bodies ---- */
    {"bodies", T(ARRAY), REQ, .len = 1,
     .help = "Bodies (at least one); particles are numbered body by body in this order."},
    {"bodies[].name", T(NAME), REQ, .help = "Unique name, used by monitors[].body."},
    {"bodies[].material", T(STRING), REQ, .len = 63, .help = "Name of a material."},
    {"bodies[].kind", T(ENUM), DEF("\"soil\""), .values = "soil|fixed|prescribed",
     .help = "soil: integrated; fixed: v = 0 (moves with the base motion); prescribed: v "
             "given by motion.  All kinds take part in every sum and carry stress."},
    {"bodies[].shape", T(OBJECT), REQ, .help = "Region or particles of the body."},
    {"bodies[].shape.type", T(ENUM), REQ, .values = "rectangle|polygon|points",
     .help = "rectangle and polygon are filled with lattice nodes; points are explicit."},
    {"bodies[].shape.min", VEC(2), REQ, .when = "type=rectangle", .units = "m",
     .help = "Lower left corner."},
    {"bodies[].shape.max", VEC(2), REQ, .when = "type=rectangle", .units = "m",
     .help = "Upper right corner (> min)."},
    {"bodies[].shape.vertices", T(POINTS), REQ, .len = 3, .when = "type=polygon", .units = "m",
     .help = "Vertices [[x, y], ...] of a simple (not self-intersecting) polygon."},
    {"bodies[].shape.points", T(POINTS), REQ, .len = 1, .when = "type=points", .units = "m",
     .help = "Particle positions [[x, y], ...], kept in this order."},
    {"bodies[].shape.volume", T(NUMBER), FROM("/lattice.dx", SCHEMA_OP_SQUARE, 1.0), GT(0),
     .when = "type=points", .units = "m^2", .help = "Volume (area) of each particle."},
    {"bodies[].constraint", T(ENUM), DEF("\"none\""), .values = "none|fix_x|fix_y",
     .when = "kind=soil", .help = "Fix one velocity component of the body's particles."},
    {"bodies[].wall", T(ENUM), DEF("\"material\""),
     .values = "material|no_slip|free_slip|friction", .when = "kind=fixed|prescribed",
     .help = "Boundary condition of an imposed body (docs/design.md section 2.11).  material: "
             "the paper's, its particles integrate the material law from the velocity "
             "gradient they see; no_slip, free_slip, friction: a wall, its particles' stress "
             "and velocity extrapolated from the adjacent soil each step (after Adami, Hu & "
             "Adams 2012); free_slip transmits no tangential traction, friction at most "
             "sigma_n tan(delta) + adhesion; with the consistent formulation a free_slip "
             "wall's particles are mirror images of the soil particles nearest their mirror "
             "points, and the particles of two wall bodies do not interact.  A wall body "
             "records its reaction as the series <name>_reaction_x and <name>_reaction_y (N/m)."},
    {"bodies[].delta", T(NUMBER), REQ, GE(0), LT(90), .when = "wall=friction", .units = "deg",
     .help = "Wall friction angle delta."},
    {"bodies[].adhesion", T(NUMBER), DEF("0"), GE(0), .when = "wall=friction", .units = "Pa",
     .help = "Adhesion: the tangential traction the wall transmits at zero normal stress."},
    {"bodies[].normal", VEC(2), OPT, .when = "wall=no_slip|free_slip|friction",
     .help = "The wall's normal, into the soil (any length but 0); without it, the direction "
             "of the soil seen from the wall's particles (a wall is a plane: one normal per "
             "body)."},
    {"bodies[].initial_velocity", VEC(2), DEF("[0, 0]"), .when = "kind=soil", .units = "m/s",
     .help = "Initial velocity."},
    {"bodies[].initial_velocity_profile", T(OBJECT), OPT, .when = "kind=soil",
     .help = "Initial velocity profile added to initial_velocity."},
    {"bodies[].initial_velocity_profile.type", T(ENUM), REQ, .values = "plate_mode",
     .help = "plate_mode: first bending mode of a clamped plate (Gray, Monaghan & Swift "
             "2001): v_y = V0 [M (cos kx - cosh kx) - N (sin kx - sinh kx)] / Q, "
             "M = sin kL + sinh kL, N = cos kL + cosh kL, Q = 2 (cos kL sinh kL - sin kL "
             "cosh kL), x from the body's smallest x (the clamped end)."},
    {"bodies[].initial_velocity_profile.length", T(NUMBER), REQ, GT(0), .units = "m",
     .help = "Plate length L."},
    {"bodies[].initial_velocity_profile.k", T(NUMBER), FROM("length", SCHEMA_OP_DIV, 1.875),
     GT(0), .units = "1/m", .help = "Wave number k (first mode: kL = 1.875)."},
    {"bodies[].initial_velocity_profile.amplitude", T(NUMBER), DEF("0.01"), .units = "m/s",
     .help = "V0."},
    {"bodies[].motion", T(OBJECT), REQ, .when = "kind=prescribed",
     .help = "Imposed velocity of a prescribed body."},
    {"bodies[].motion.type", T(ENUM), REQ, .values = "constant|sinusoid|rotation",
     .help = "constant: v = velocity; sinusoid: v = velocity + amplitude sin(2 pi f t + "
             "phase); rotation: v = velocity + omega e_z x (x - center)."},
    {"bodies[].motion.velocity", VEC(2), REQ, .when = "type=constant", .units = "m/s",
     .help = "Velocity."},
    {"bodies[].motion.velocity", VEC(2), DEF("[0, 0]"), .when = "type=sinusoid|rotation",
     .units = "m/s", .help = "Mean (translation) velocity."},
    {"bodies[].motion.amplitude", VEC(2), REQ, .when = "type=sinusoid", .units = "m/s",
     .help = "Velocity amplitude."},
    {"bodies[].motion.frequency", T(NUMBER), REQ, GT(0), .when = "type=sinusoid",
     .units = "Hz", .help = "Frequency."},
    {"bodies[].motion.phase", T(NUMBER), DEF("0"), .when = "type=sinusoid", .units = "deg",
     .help = "Phase."},
    {"bodies[].motion.center", VEC(2), REQ, .when = "type=rotation", .units = "m",
     .help = "Centre of rotation."},
    {"bodies[].motion.omega", T(NUMBER), REQ, .when = "type=rotation", .units = "rad/s",
     .help = "Angular velocity, counter-clockwise positive."},

    /* ---- stages ---- */
    {"stages", T(ARRAY), REQ, .len = 1, .help = "Load stages, run one after the other."},
    {"stages[].name", T(NAME), FROM("stage", SCHEMA_OP_INDEX_NAME, 0), .help = "Stage name."},
    {"stages[].type", T(ENUM), DEF("\"dynamic\""), .values = "dynamic|strength_reduction",
     .help = "dynamic: a load stage; strength_reduction: the factor of safety F searched by "
             "strength reduction (docs/design.md section 2.20): the stages up to this one run "
             "again and again with c, c_r, sigma_t, tan(phi) and tan(psi) divided by F, and a "
             "trial fails when this stage reaches its duration before until.kinetic_energy_ratio "
             "is met (required).  The stages after it continue the lowest failing trial's "
             "particles into run-out with its reduced strength.  At most one such stage; "
             "`sphsoil run` and the service run the search."},
    {"stages[].search", T(OBJECT), DEF("{}"), .when = "type=strength_reduction",
     .help = "The search of a strength_reduction stage."},
    {"stages[].search.range", VEC(2), DEF("[0.5, 4]"),
     .help = "[lo, hi]: F = lo must settle and F = hi fail (0 < lo < hi)."},
    {"stages[].search.tolerance", T(NUMBER), DEF("0.01"), GT(0),
     .help = "Bisection until the failing and the settling F differ by at most this."},
    {"stages[].duration", T(NUMBER), REQ, GT(0), .units = "s",
     .help = "Duration (the longest, with until)."},
    {"stages[].gravity", VEC(2), DEF("[0, 0]"), .units = "m/s^2", .help = "Gravity."},
    {"stages[].ramp", T(NUMBER), DEF("0"), GE(0), .units = "s",
     .help = "Gravity and the body acceleration grow linearly from 0 over this time "
             "(at most duration); 0 applies them at once."},
    ACCEL_KEYS("stages[].acceleration", "Horizontal body acceleration on every particle"),
    ACCEL_KEYS("stages[].base_acceleration",
               "Horizontal acceleration of the moving base (all fixed particles); with "
               "absorbing_base, of the outcropping motion that enters through it"),
    {"stages[].base_acceleration.baseline_correction", T(BOOL), DEF("true"),
     .when = "type=record",
     .help = "Remove the drift of the integrated base velocity (the least-squares c2 t^2 + "
             "c3 t^3 of the displacement)."},
    {"stages[].base_acceleration.baseline_correction", T(BOOL), DEF("false"),
     .when = "type=constant|sinusoid",
     .help = "Must stay false: a constant or sinusoid is integrated exactly, and the "
             "correction would remove its true motion (a t^2 / 2 for a constant a)."},
    {"stages[].damping", T(OBJECT), DEF("{}"),
     .help = "Damping of soil particles (dynamic relaxation)."},
    {"stages[].damping.type", T(ENUM), DEF("\"none\""), .values = "none|viscous|kinetic",
     .help = "viscous: a -= coefficient v; kinetic: velocities zeroed at kinetic energy "
             "peaks."},
    {"stages[].damping.coefficient", T(NUMBER), REQ, GT(0), .when = "type=viscous",
     .units = "1/s", .help = "Viscous damping coefficient."},
    {"stages[].until", T(OBJECT), DEF("{}"), .help = "Early end of the stage."},
    {"stages[].until.kinetic_energy_ratio", T(NUMBER), OPT, GT(0), LT(1),
     .help = "The stage ends when the kinetic energy falls below this times its peak in "
             "the stage."},
    {"stages[].until.min_duration", T(NUMBER), DEF("0"), GE(0), .units = "s",
     .help = "The criterion is not tested before this stage time (at most duration)."},
    {"stages[].reset_displacement", T(BOOL), DEF("false"),
     .help = "Zero displacements and strains at the start of the stage."},
    {"stages[].output", T(OBJECT), DEF("{}"), .help = "Output intervals."},
    {"stages[].output.frame_interval", T(NUMBER), FROM("../duration", SCHEMA_OP_MUL, 0.02),
     GT(0), .units = "s", .help = "Time between frames."},
    {"stages[].output.series_interval", T(NUMBER),
     FROM("frame_interval", SCHEMA_OP_MUL, 0.05), GT(0), .units = "s",
     .help = "Time between series records (at most frame_interval)."},

    /* ---- interfaces ---- */
    {"interfaces", T(ARRAY), DEF("[]"), .len = 0,
     .help = "Contacts between two soil bodies (docs/design.md section 2.11); without one "
             "two bodies in contact are bonded, their particles summed as one body's."},
    {"interfaces[].body", T(STRING), REQ, .len = 63,
     .help = "The body that slides (it keeps the slip): name of a soil body."},
    {"interfaces[].on", T(STRING), REQ, .len = 63,
     .help = "The body it rests on: name of another soil body."},
    {"interfaces[].type", T(ENUM), DEF("\"friction\""), .values = "bonded|friction",
     .help = "bonded: the bodies summed as one (as without the entry); friction: Coulomb "
             "contact, the tangential traction at most -sigma_n tan(delta) + adhesion."},
    {"interfaces[].delta", T(NUMBER), REQ, GE(0), LT(90), .when = "type=friction",
     .units = "deg", .help = "Interface friction angle."},
    {"interfaces[].adhesion", T(NUMBER), DEF("0"), GE(0), .when = "type=friction",
     .units = "Pa", .help = "Interface adhesion (shear strength at zero normal stress)."},
    {"interfaces[].normal_lag", T(NUMBER), DEF("0.01"), GE(0), .when = "type=friction",
     .units = "s",
     .help = "The time over which the interface's strength follows a change of its normal "
             "force (Prakash & Clifton 1993); 0: at once (the bodies then hop and ring while "
             "they slide)."},

    /* ---- monitors ---- */
    {"monitors", T(ARRAY), DEF("[]"), .len = 0,
     .help = "Series recorded besides the built-in ones (time step dt stage kinetic_energy "
             "strain_energy external_work boundary_work viscous_dissipation "
             "plastic_dissipation damping_dissipation energy_error)."},
    {"monitors[].name", T(NAME), REQ,
     .help = "Unique series name, not one of the built-in series."},
    {"monitors[].type", T(ENUM), REQ,
     .values = "displacement|point_displacement|reaction|volume_change|failed_count|"
               "max_displacement|center_of_mass_displacement|center_of_mass_velocity|front|"
               "surface_height",
     .help = "displacement: mean displacement of a body's particles; point_displacement: of "
             "the particle nearest point; reaction: force of the other particles on a body / "
             "width; volume_change: V0 - V of a body (m^2, positive in compression); "
             "failed_count: particles that have yielded; max_displacement: largest "
             "displacement magnitude; center_of_mass_displacement, center_of_mass_velocity: "
             "of a body's centre of mass; front: the position, along direction, that "
             "encloses fraction of a body's mass; surface_height: the top of a body at the "
             "station x, above base (one monitor per station of a height profile)."},
    {"monitors[].body", T(STRING), REQ, .len = 63,
     .when = "type=displacement|reaction|volume_change|center_of_mass_displacement|"
             "center_of_mass_velocity|front|surface_height",
     .help = "Name of a body."},
    {"monitors[].body", T(STRING), OPT, .len = 63,
     .when = "type=point_displacement|failed_count|max_displacement",
     .help = "Name of a body; absent: all particles."},
    {"monitors[].component", T(ENUM), REQ, .values = "x|y",
     .when = "type=displacement|point_displacement|reaction|center_of_mass_displacement|"
             "center_of_mass_velocity",
     .help = "Component."},
    {"monitors[].point", VEC(2), REQ, .when = "type=point_displacement", .units = "m",
     .help = "The particle nearest this initial position is followed (by its identity, "
             "whatever the particles' order)."},
    {"monitors[].direction", T(ENUM), DEF("\"+x\""), .values = "+x|-x|+y|-y",
     .when = "type=front",
     .help = "The front moves this way: +x reports the smallest x with at least fraction of "
             "the body's mass at or behind it (x_b <= x), -x the largest x with that mass at "
             "or beyond it (x_b >= x)."},
    {"monitors[].fraction", T(NUMBER), DEF("0.99"), GT(0), LE(1), .when = "type=front",
     .help = "Fraction of the body's mass the front encloses (1: the outermost particle)."},
    {"monitors[].x", T(NUMBER), REQ, .when = "type=surface_height", .units = "m",
     .help = "Station: the particles of the body with x - dx/2 <= x_b < x + dx/2 are the "
             "column whose top is reported (highest y_b + dx/2)."},
    {"monitors[].base", T(NUMBER), DEF("0"), .when = "type=surface_height", .units = "m",
     .help = "The height is measured above this elevation; an empty column reads 0."},
    {"monitors[].scale", T(NUMBER), DEF("1"),
     .help = "Factor on the value (e.g. -1 for settlement positive downward)."},
    {"monitors[].width", T(NUMBER), DEF("1"), GT(0), .when = "type=reaction", .units = "m",
     .help = "The reaction is divided by it (1: force per m; the loaded width: stress)."},

    /* ---- output ---- */
    {"output", T(OBJECT), DEF("{}"), .help = "Result file."},
    {"output.float32", T(BOOL), DEF("false"), .help = "Store frame fields as float32."},
    {"output.checkpoint_interval", T(NUMBER), OPT, GT(0), .units = "s",
     .help = "Simulated time between checkpoints (next to the result file, RESULT.ckpt), "
             "from which `sphsoil resume` continues the run exactly; absent: none unless the "
             "caller asks (docs/restart.md)."},
    {"output.checkpoint_wall_interval", T(NUMBER), OPT, GT(0), .units = "s",
     .help = "Wall time between checkpoints (as checkpoint_interval; either or both)."},
};
/* clang-format on */

/* ---- the table: base_keys with the keys of the registered models ---- */

/* Room for the models' keys and their strings; a model key that does not
 * fit is left out (tests/test_material.c checks that every one is in). */
#define SCHEMA_MODEL_KEYS_MAX 128
#define SCHEMA_POOL 16384

static schema_key table[sizeof base_keys / sizeof base_keys[0] + SCHEMA_MODEL_KEYS_MAX];
static size_t ntable;
static char pool[SCHEMA_POOL];
static size_t npool;
static pthread_once_t table_once = PTHREAD_ONCE_INIT;

#ifdef __GNUC__
__attribute__((format(printf, 1, 2)))
#endif
static const char *
pool_printf(const char *fmt, ...)
{
  va_list ap;
  int r;
  va_start(ap, fmt);
  r = vsnprintf(pool + npool, sizeof pool - npool, fmt, ap);
  va_end(ap);
  if (r < 0 || (size_t)r >= sizeof pool - npool)
    return NULL;
  npool += (size_t)r + 1;
  return pool + npool - (size_t)r - 1;
}

static int same_text(const char *a, const char *b)
{
  return a == b || (a && b && strcmp(a, b) == 0);
}

/* The same entry, the condition aside. */
static int same_entry(const schema_key *a, const schema_key *b)
{
  return same_text(a->path, b->path) && a->type == b->type && a->presence == b->presence &&
         same_text(a->def, b->def) && a->op == b->op && a->factor == b->factor &&
         a->lo_kind == b->lo_kind && a->hi_kind == b->hi_kind && a->lo == b->lo && a->hi == b->hi &&
         a->len == b->len && same_text(a->values, b->values) && same_text(a->units, b->units) &&
         same_text(a->help, b->help);
}

/* Does model m have an entry equal to k? */
static int model_has(const mat_model *m, const schema_key *k)
{
  size_t j;
  for (j = 0; j < m->nkeys; j++)
    if (same_entry(&m->keys[j], k))
      return 1;
  return 0;
}

/* The models' keys below materials[]: each distinct entry once, in
 * registry order, allowed when materials[].model is one of the models
 * that have it ("model=mohr_coulomb|drucker_prager"). */
static void add_model_keys(void)
{
  size_t i, j, i2;
  for (i = 0; i < models_count(); i++) {
    const mat_model *m = models_at(i);
    for (j = 0; j < m->nkeys && ntable < sizeof table / sizeof table[0]; j++) {
      schema_key k = m->keys[j];
      char when[512];
      size_t l;
      for (i2 = 0; i2 < i && !model_has(models_at(i2), &k); i2++)
        ;
      if (i2 < i)
        continue; /* an earlier model has it: added then */
      l = (size_t)snprintf(when, sizeof when, "model=%s", m->name);
      for (i2 = i + 1; i2 < models_count() && l < sizeof when; i2++)
        if (model_has(models_at(i2), &k))
          l += (size_t)snprintf(when + l, sizeof when - l, "|%s", models_at(i2)->name);
      k.path = pool_printf("materials[].%s", m->keys[j].path);
      k.when = pool_printf("%s", when);
      if (k.path && k.when)
        table[ntable++] = k;
    }
  }
}

/* The names of the models, '|' separated. */
static const char *model_names(void)
{
  char names[1024] = "";
  size_t i, l = 0;
  for (i = 0; i < models_count(); i++) {
    snprintf(names + l, sizeof names - l, "%s%s", i ? "|" : "", models_at(i)->name);
    l = strlen(names);
  }
  return pool_printf("%s", names);
}

static int is_material_key(const char *path)
{
  return strncmp(path, "materials[].", 12) == 0;
}

static void table_build(void)
{
  size_t i, n = sizeof base_keys / sizeof base_keys[0];
  for (i = 0; i < n; i++) {
    table[ntable] = base_keys[i];
    if (strcmp(base_keys[i].path, "materials[].model") == 0)
      table[ntable].values = model_names();
    ntable++;
    if (is_material_key(base_keys[i].path) &&
        !(i + 1 < n && is_material_key(base_keys[i + 1].path)))
      add_model_keys();
  }
}

const schema_key *schema_keys(size_t *n)
{
  pthread_once(&table_once, table_build);
  if (n)
    *n = ntable;
  return table;
}

int schema_find(const char *pattern)
{
  size_t i, n;
  const schema_key *k = schema_keys(&n);
  for (i = 0; i < n; i++)
    if (strcmp(k[i].path, pattern) == 0)
      return (int)i;
  return -1;
}

size_t schema_parent_len(const char *path)
{
  const char *dot = strrchr(path, '.');
  return dot ? (size_t)(dot - path) : 0;
}

const char *schema_last(const char *path)
{
  const char *dot = strrchr(path, '.');
  return dot ? dot + 1 : path;
}

int schema_enum_index(const char *values, const char *s)
{
  size_t ls = strlen(s);
  int idx = 0;
  const char *p = values;
  while (p) {
    const char *bar = strchr(p, '|');
    size_t lv = bar ? (size_t)(bar - p) : strlen(p);
    if (lv == ls && strncmp(p, s, ls) == 0)
      return idx;
    idx++;
    p = bar ? bar + 1 : NULL;
  }
  return -1;
}

void schema_range_text(const schema_key *k, char *buf, size_t len)
{
  if (len == 0)
    return;
  buf[0] = '\0';
  if (k->lo_kind != SCHEMA_UNBOUNDED && k->hi_kind != SCHEMA_UNBOUNDED) {
    if (k->lo == k->hi)
      snprintf(buf, len, "%.10g", k->lo);
    else
      snprintf(buf, len, "%c%.10g, %.10g%c", k->lo_kind == SCHEMA_OPEN ? '(' : '[', k->lo, k->hi,
               k->hi_kind == SCHEMA_OPEN ? ')' : ']');
  } else if (k->lo_kind != SCHEMA_UNBOUNDED) {
    snprintf(buf, len, "%s %.10g", k->lo_kind == SCHEMA_OPEN ? ">" : ">=", k->lo);
  } else if (k->hi_kind != SCHEMA_UNBOUNDED) {
    snprintf(buf, len, "%s %.10g", k->hi_kind == SCHEMA_OPEN ? "<" : "<=", k->hi);
  }
}

/* ---- Markdown reference ---- */

#define MD_MAX 65536

typedef struct md_buf {
  char *s;
  size_t len, cap;
} md_buf;

#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
static void
md_printf(md_buf *b, const char *fmt, ...)
{
  va_list ap;
  int r;
  if (b->len + 1 >= b->cap)
    return;
  va_start(ap, fmt);
  r = vsnprintf(b->s + b->len, b->cap - b->len, fmt, ap);
  va_end(ap);
  if (r < 0)
    return;
  b->len += (size_t)r;
  if (b->len >= b->cap)
    b->len = b->cap - 1; /* truncated: the test suite checks this never happens */
}

/* "a|b|c" as "`a`, `b`, `c`" (a '|' would break the Markdown table). */
static void md_values(md_buf *b, const char *values, const char *sep)
{
  const char *p = values;
  int first = 1;
  while (p) {
    const char *bar = strchr(p, '|');
    int lv = bar ? (int)(bar - p) : (int)strlen(p);
    md_printf(b, "%s`%.*s`", first ? "" : sep, lv, p);
    first = 0;
    p = bar ? bar + 1 : NULL;
  }
}

static void md_type(md_buf *b, const schema_key *k)
{
  switch (k->type) {
  case SCHEMA_NUMBER: md_printf(b, "number"); break;
  case SCHEMA_INTEGER: md_printf(b, "integer"); break;
  case SCHEMA_STRING: md_printf(b, "string"); break;
  case SCHEMA_NAME: md_printf(b, "name"); break;
  case SCHEMA_BOOL: md_printf(b, "boolean"); break;
  case SCHEMA_ENUM:
    md_printf(b, "one of ");
    md_values(b, k->values, ", ");
    break;
  case SCHEMA_VECTOR: md_printf(b, "%zu numbers", k->len); break;
  case SCHEMA_POINTS: md_printf(b, "array of [x, y] (at least %zu)", k->len); break;
  case SCHEMA_OBJECT: md_printf(b, "object"); break;
  case SCHEMA_ARRAY:
    if (k->len)
      md_printf(b, "array of objects (at least %zu)", k->len);
    else
      md_printf(b, "array of objects");
    break;
  }
}

static void md_presence(md_buf *b, const schema_key *k)
{
  switch (k->presence) {
  case SCHEMA_OPTIONAL: md_printf(b, "optional"); break;
  case SCHEMA_REQUIRED: md_printf(b, "required"); break;
  case SCHEMA_DEFAULT: md_printf(b, "default `%s`", k->def); break;
  case SCHEMA_COMPUTED:
    switch (k->op) {
    case SCHEMA_OP_MUL:
      if (k->factor == 1.0)
        md_printf(b, "default: `%s`", k->def);
      else
        md_printf(b, "default: %g x `%s`", k->factor, k->def);
      break;
    case SCHEMA_OP_DIV: md_printf(b, "default: %g / `%s`", k->factor, k->def); break;
    case SCHEMA_OP_SQUARE: md_printf(b, "default: `%s`^2", k->def); break;
    case SCHEMA_OP_INDEX_NAME: md_printf(b, "default `\"%s<i>\"`", k->def); break;
    case SCHEMA_OP_NONE: break;
    }
    break;
  }
}

static void md_when(md_buf *b, const char *when)
{
  const char *eq = strchr(when, '=');
  if (when[0] == '!')
    md_printf(b, " Only without `%s`.", when + 1);
  else if (!eq)
    md_printf(b, " Only with `%s`.", when);
  else {
    const char *bar = strchr(eq + 1, '|');
    int several = bar && strchr(bar + 1, '|');
    md_printf(b, " Only when `%.*s` is %s", (int)(eq - when), when, several ? "one of " : "");
    md_values(b, eq + 1, several ? ", " : " or ");
    md_printf(b, ".");
  }
}

static void md_row(md_buf *b, const schema_key *k)
{
  char range[64];
  schema_range_text(k, range, sizeof range);
  md_printf(b, "| `%s` | ", k->path);
  md_type(b, k);
  md_printf(b, " | ");
  md_presence(b, k);
  md_printf(b, " | %s | %s | %s", range, k->units ? k->units : "", k->help);
  if (k->when)
    md_when(b, k->when);
  md_printf(b, " |\n");
}

static void md_table_head(md_buf *b)
{
  md_printf(b, "| Key | Type | Required / default | Range | Units | Description |\n"
               "|---|---|---|---|---|---|\n");
}

static char md_storage[MD_MAX];
static pthread_once_t md_once = PTHREAD_ONCE_INIT;

/* The models' rules between keys, each distinct one once, each followed by
 * "; ". */
static void model_rules(char *buf, size_t len)
{
  size_t i, j, l = 0;
  buf[0] = '\0';
  for (i = 0; i < models_count(); i++) {
    const char *r = models_at(i)->rules;
    for (j = 0; j < i && !same_text(models_at(j)->rules, r); j++)
      ;
    if (!r || !r[0] || j < i)
      continue;
    snprintf(buf + l, len - l, "%s; ", r);
    l = strlen(buf);
  }
}

static void md_build(void)
{
  md_buf b = {md_storage, 0, sizeof md_storage};
  size_t n, i;
  const schema_key *keys = schema_keys(&n);
  char rules[1024];

  model_rules(rules, sizeof rules);
  md_printf(&b,
            "# Case reference (schema_version %d)\n\n"
            "A case is one JSON object.  Every key is listed below by its path; `[]` stands "
            "for any array index.  Unknown keys, wrong types and values out of range are "
            "errors that name the path and the rule, and all errors of a case are reported "
            "at once.  Units are SI (m, s, kg, Pa); material angles are in degrees.  A range "
            "`(a, b]` is open at a and closed at b.  A key marked \"Only when\" is an error "
            "elsewhere.  `sphsoil check` prints the case with every default filled in.\n\n"
            "Further rules: names are unique within materials, bodies, stages and monitors; "
            "bodies[].material and monitors[].body must name existing entries; %s"
            "every rectangle or polygon body holds at least one lattice node; particles of "
            "different bodies are at least dx / 2 apart; record times increase.\n\n",
            SPHSOIL_SCHEMA_VERSION, rules);

  md_printf(&b, "## Top-level keys\n\n");
  md_table_head(&b);
  for (i = 0; i < n; i++)
    if (!strchr(keys[i].path, '.') && !strchr(keys[i].path, '['))
      md_row(&b, &keys[i]);

  for (i = 0; i < n; i++) {
    size_t j;
    const schema_key *k = &keys[i];
    if (strchr(k->path, '.') || (k->type != SCHEMA_OBJECT && k->type != SCHEMA_ARRAY))
      continue;
    md_printf(&b, "\n## %s\n\n", k->path);
    md_table_head(&b);
    for (j = 0; j < n; j++) {
      size_t lk = strlen(k->path);
      const char *p = keys[j].path;
      if (strncmp(p, k->path, lk) == 0 && (p[lk] == '.' || p[lk] == '['))
        md_row(&b, &keys[j]);
    }
  }
  md_printf(&b, "\n<!-- end of case reference -->\n");
}

const char *schema_markdown(void)
{
  pthread_once(&md_once, md_build);
  return md_storage;
}
