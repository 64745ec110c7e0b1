/* C reference for benchmarks/bench_ellipse_to_joint.py: the full joint
 * stiffness K_q = J^T K_F J (Eq. 21 in full, ERRATA 6) of one foot ellipse
 * K_F (Eq. 20, passed in as K11, K12, K22) at n postures, with J of Eq. (11)
 * written with q = knee + hip, sin(pi/2 + q) = cos q, cos(pi/2 + q) = -sin q:
 *
 *   J = [[-l1 cos q, -l1 cos q - l2 cos hip],
 *        [ l1 sin q,  l1 sin q + l2 sin hip]]
 *
 * out holds K_q as an (n, 2, 2) C-ordered array of doubles, the layout
 * pamleg returns.  Built by the benchmark with
 *
 *   gcc -O3 -march=native -ffast-math -fPIC -shared c_reference.c -lm
 *
 * so that gcc calls glibc's vector sin/cos (libmvec, _ZGVdN4v_sin ...).
 *
 * Why the sines and cosines are computed in separate loops over a block:
 * in one loop gcc fuses sin(q) and cos(q) into one scalar sincos() call
 * (its cse_sincos pass runs before the vectoriser) and sincos has no vector
 * variant that gcc 12 uses, so nothing would be vectorised.  A block of
 * BLOCK postures stays in L1 cache between the loops.
 */
#include <math.h>
#include <stddef.h>

#define BLOCK 256

void ellipse_to_joint_c(double l1, double l2, double K11, double K12, double K22,
                        const double *restrict knee, const double *restrict hip,
                        double *restrict out, ptrdiff_t n)
{
    double sq[BLOCK], cq[BLOCK], sh[BLOCK], ch[BLOCK];
    for (ptrdiff_t start = 0; start < n; start += BLOCK) {
        ptrdiff_t m = n - start < BLOCK ? n - start : BLOCK;
        const double *k = knee + start, *h = hip + start;
        double *o = out + 4 * start;
        for (ptrdiff_t i = 0; i < m; ++i) {
            sq[i] = sin(k[i] + h[i]);
            sh[i] = sin(h[i]);
        }
        for (ptrdiff_t i = 0; i < m; ++i) {
            cq[i] = cos(k[i] + h[i]);
            ch[i] = cos(h[i]);
        }
        for (ptrdiff_t i = 0; i < m; ++i) {
            double J11 = -l1 * cq[i];
            double J12 = J11 - l2 * ch[i];
            double J21 = l1 * sq[i];
            double J22 = J21 + l2 * sh[i];
            double k01 = J11 * J12 * K11 + (J11 * J22 + J21 * J12) * K12 + J21 * J22 * K22;
            o[4 * i + 0] = J11 * J11 * K11 + 2.0 * J11 * J21 * K12 + J21 * J21 * K22;
            o[4 * i + 1] = k01;
            o[4 * i + 2] = k01;
            o[4 * i + 3] = J12 * J12 * K11 + 2.0 * J12 * J22 * K12 + J22 * J22 * K22;
        }
    }
}
