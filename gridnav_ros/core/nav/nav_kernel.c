/* Copyright 2026 gridnav_ros developers
 *
 * Licensed under the Apache License, Version 2.0 (the "License");
 * you may not use this file except in compliance with the License.
 * You may obtain a copy of the License at
 *
 *     http://www.apache.org/licenses/LICENSE-2.0
 *
 * Unless required by applicable law or agreed to in writing, software
 * distributed under the License is distributed on an "AS IS" BASIS,
 * WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
 * See the License for the specific language governing permissions and
 * limitations under the License.
 */

/* The compiled navigation kernel: VecNav's robot motion, laser and collision test (core/nav/vec.py) in C.
 *
 * Built and loaded as the arena's kernel is (core/base/cbuild.py: plain C99, -ffp-contract=off).  Each
 * function does the numpy path's floating-point operations in the same order, so the results are the same
 * bits.  The only transcendental functions called are libm's sin and cos, which core/robots/ssmr.py's
 * arc_step calls through Python's math module; the beam directions (numpy's cos and sin) come from numpy.
 * Arrays are C-contiguous float64; idx lists the n worlds to work on.
 */

#include <math.h>
#include <stdint.h>

/* libm's sin and cos called one by one: a compiler would join sin(x), cos(x) into sincos(x). */
static double (*volatile libm_sin)(double) = sin;
static double (*volatile libm_cos)(double) = cos;

/* VecNav.step's motion: pose (K, 3) of worlds idx after dt at the commands (v, w) (K,) -- arc_step (with
 * wheel_speeds and body_velocity for the skid-steer robot, ssmr != 0: its r, c and x_icr), theta wrapped
 * to (-pi, pi] as wrap_angle does. */
void gridnav_nav_drive(int64_t n, const int64_t *idx, double *pose, const double *v, const double *w, double dt,
                       int64_t ssmr, double r, double c, double x_icr)
{
    const double two_pi = 2.0 * 3.141592653589793, pi = 3.141592653589793;
    for (int64_t i = 0; i < n; i++) {
        const int64_t k = idx[i];
        double vx = v[k], vy = 0.0, omega = w[k];
        if (ssmr) {
            const double wl = (v[k] - c * w[k]) / r, wr = (v[k] + c * w[k]) / r;
            vx = r * (wl + wr) / 2.0;
            omega = r * (-wl + wr) / (2.0 * c);
            vy = -x_icr * omega;
        }
        double *p = pose + 3 * k;
        const double half = 0.5 * omega * dt;
        const double chord = half == 0.0 ? dt : dt * libm_sin(half) / half;
        const double mid = p[2] + half, cm = libm_cos(mid), sm = libm_sin(mid);
        p[0] = p[0] + chord * (vx * cm - vy * sm);
        p[1] = p[1] + chord * (vx * sm + vy * cm);
        const double wrapped = remainder(p[2] + omega * dt, two_pi);
        p[2] = wrapped <= -pi ? pi : wrapped;
    }
}

/* geometry.cast for worlds idx: ranges (K, B) from pose (K, 3) along dirs (n, B, 2) to the segments (S, 4)
 * and the circles (K, M, 3), at most max_range.  hit (K,) (NULL: not wanted): VecNav.step's collision, the
 * robot's disc (rr = robot_radius^2) within a segment (geometry.segment_distance2) or a circle. */
void gridnav_nav_cast(int64_t n, const int64_t *idx, int64_t B, int64_t S, int64_t M, const double *pose,
                      const double *dirs, const double *seg, const double *circles, double max_range,
                      double *ranges, uint8_t *hit, double radius, double rr)
{
    for (int64_t i = 0; i < n; i++) {
        const int64_t k = idx[i];
        const double ox = pose[3 * k], oy = pose[3 * k + 1];
        const double *C = circles + 3 * M * k;
        for (int64_t j = 0; j < B; j++) {
            const double dx = dirs[2 * (B * i + j)], dy = dirs[2 * (B * i + j) + 1];
            double best = INFINITY;
            for (int64_t s = 0; s < S; s++) {
                const double *q = seg + 4 * s;
                const double ex = q[2] - q[0], ey = q[3] - q[1], wx = q[0] - ox, wy = q[1] - oy;
                const double den = dx * ey - dy * ex;
                if (den == 0.0)
                    continue;
                const double u = (wx * dy - wy * dx) / den;
                if (!(u >= 0.0 && u <= 1.0))
                    continue;
                const double t = (wx * ey - wy * ex) / den;
                if (t >= 0.0 && t < best)
                    best = t;
            }
            best = best < max_range ? best : max_range;
            for (int64_t m = 0; m < M; m++) {
                const double cx = C[3 * m] - ox, cy = C[3 * m + 1] - oy, r2 = C[3 * m + 2] * C[3 * m + 2];
                const double b = cx * dx + cy * dy;
                const double perp2 = (cx * cx + cy * cy) - b * b;
                const double gap = r2 - perp2, half = sqrt(gap > 0.0 ? gap : 0.0);
                if (perp2 <= r2 && b + half > 0.0) {
                    const double d = b - half > 0.0 ? b - half : 0.0;
                    best = d < best ? d : best;
                }
            }
            ranges[B * k + j] = best;
        }
        if (!hit)
            continue;
        uint8_t h = 0;
        for (int64_t s = 0; s < S && !h; s++) {
            const double *q = seg + 4 * s;
            const double ex = q[2] - q[0], ey = q[3] - q[1], wx = ox - q[0], wy = oy - q[1];
            double t = (wx * ex + wy * ey) / (ex * ex + ey * ey);
            t = t > 0.0 ? (t < 1.0 ? t : 1.0) : 0.0;
            const double qx = wx - t * ex, qy = wy - t * ey;
            h = qx * qx + qy * qy < rr;
        }
        for (int64_t m = 0; m < M && !h; m++) {
            const double cx = C[3 * m] - ox, cy = C[3 * m + 1] - oy, reach = C[3 * m + 2] + radius;
            h = cx * cx + cy * cy < reach * reach;
        }
        hit[k] = h;
    }
}
