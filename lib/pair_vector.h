/*
 * pair_vector.h -- the lane operations of lib/pair_laws.h that every GCC
 * vector instance shares (lib/pair_simd.c): lane-wise IEEE operations,
 * comparisons that give all-ones masks.  Included before each instance,
 * after its vd, vm and vi; lib/pair_sweep.h undefines them.
 */
#define SEL(m, a, b) ((vd)(((vm)(a) & (m)) | ((vm)(b) & ~(m))))
#define AND(a, m) ((vd)((vm)(a) & (m)))
#define COUNT(c, m) ((c) -= (m)) /* m is -1 where true */
#define LANE(v, i) ((v)[i])
#define ACTIVE(q, len) (((vi){0} + (long long)(q)) < (len))
