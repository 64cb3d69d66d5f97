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

/* The compiled arena kernel: seed 004's arena (gridnav_ros/core/arena.py, VecArena) in C.
 *
 * gridnav_ros/core/arena.py compiles this file with the system's C compiler at first use
 * (plain C99, no Python headers, through gridnav_ros/core/cbuild.py), caches the shared
 * library and calls it through ctypes.  Every function mirrors a method of VecArena (named
 * in its comment) and gives the same numbers: the same floating-point operations in the
 * same order (compile with -ffp-contract=off: a fused multiply-add would round
 * differently).  No transcendental function is called: the velocities of the waves due
 * in a step are computed by numpy (VecArena._wave_velocity) and passed in, and the beam
 * directions and wall terms of the scan come from VecArena's own arrays.
 *
 * Arrays are C-contiguous, one row per arena: obstacle slots (K, S) as float64 (double) and
 * bool (uint8_t, 0 or 1), the agents (K, 2) float64, frames (K, F, H, W) uint8.
 */

#include <math.h>
#include <stdint.h>
#include <string.h>

enum { WAVE = 16, BACKGROUND = 128, OBSTACLE = 0, AGENT = 255 };

/* The first live slot s >= from of a row of S (S if none): dead slots are skipped 8 at a time. */
static inline int64_t next_live(const uint8_t *alive, int64_t from, int64_t S)
{
    int64_t s = from;
    while (s < S) {
        if ((s & 7) == 0 && s + 8 <= S) {
            uint64_t v;
            memcpy(&v, alive + s, sizeof v);
            if (v == 0) {
                s += 8;
                continue;
            }
        }
        if (alive[s])
            return s;
        s++;
    }
    return S;
}

/* floor(x) for |x| < 2^62, as an integer (exact: the same value as libm's floor). */
static inline int64_t floor_int(double x)
{
    int64_t i = (int64_t)x;
    return (double)i > x ? i - 1 : i;
}

/* pos[s] += vel[s] * dt for s < n: numpy's np.add(pos, vel * dt), elementwise (the same roundings). */
static void move_slots(double *restrict pos, const double *restrict vel, int64_t n, double dt)
{
    int64_t s = 0;
#if defined(__GNUC__)
    typedef double v4d __attribute__((vector_size(32), aligned(8)));   /* unaligned loads and stores */
    const v4d dt4 = {dt, dt, dt, dt};
    for (; s + 4 <= n; s += 4) {
        v4d v = *(const v4d *)(vel + s);
        v4d x = *(v4d *)(pos + s);
        v4d step = v * dt4;
        *(v4d *)(pos + s) = x + step;
    }
#endif
    for (; s < n; s++)
        pos[s] += vel[s] * dt;
}

/* The drawing parameters of VecArena._draw for one frame size. */
typedef struct {
    int64_t size;       /* frame side [pixels] */
    double scale;       /* size / config.size */
    double rr;          /* (radius * scale)^2 */
    int64_t lo, hi;     /* the pixel offsets from the centre's pixel that can be inside */
} draw_t;

/* VecArena._draw for one disc: a pixel (i, j) is the disc's when ((j + .5) - cx)^2 + ((i + .5) - cy)^2
 * <= rr, with cx, cy the centre scaled to the frame, and so is the pixel holding the centre. */
static void draw_disc(uint8_t *img, const draw_t *d, double x, double y, uint8_t value)
{
    const double cx = x * d->scale, cy = y * d->scale;
    if (!(fabs(cx) < 1e9 && fabs(cy) < 1e9))      /* far off the frame (or not a number): nothing to draw */
        return;
    const int64_t fx = floor_int(cx), fy = floor_int(cy), size = d->size;
    const double rr = d->rr;
    /* the columns and rows on the frame (numpy gives the others an infinite term: never inside) */
    const int64_t j0 = fx + d->lo < 0 ? 0 : fx + d->lo, j1 = fx + d->hi >= size ? size - 1 : fx + d->hi;
    const int64_t i0 = fy + d->lo < 0 ? 0 : fy + d->lo, i1 = fy + d->hi >= size ? size - 1 : fy + d->hi;
    if (j0 > j1 || i0 > i1)
        return;
    double ex[j1 - j0 + 1];
    for (int64_t j = j0; j <= j1; j++) {
        const double e = ((double)j + 0.5) - cx;
        ex[j - j0] = e * e;
    }
    for (int64_t i = i0; i <= i1; i++) {
        const double e = ((double)i + 0.5) - cy;
        const double ey = e * e;
        uint8_t *row = img + i * size;
        for (int64_t j = j0; j <= j1; j++) {
            const uint8_t old = row[j];
            row[j] = ex[j - j0] + ey <= rr ? value : old;
        }
    }
    if (fx >= 0 && fx < size && fy >= 0 && fy < size)   /* the pixel holding the centre */
        img[fy * size + fx] = value;
}

/* VecArena._paint for one arena: the background, its live obstacles, then its agent at (ax, ay). */
static void draw_frame(uint8_t *img, const draw_t *d, int64_t S, const double *px, const double *py,
                       const uint8_t *alive, double ax, double ay)
{
    memset(img, BACKGROUND, (size_t)(d->size * d->size));
    for (int64_t s = next_live(alive, 0, S); s < S; s = next_live(alive, s + 1, S))
        draw_disc(img, d, px[s], py[s], OBSTACLE);
    draw_disc(img, d, ax, ay, AGENT);
}

/* VecArena.render and VecArena._render_frame: frames of the n arenas idx (NULL: 0..n-1).
 * The agent of arena k is at (ax[k * astride], ay[k * astride]); arena idx[i]'s frame is written
 * at out + (by_arena ? idx[i] : i) * out_stride. */
void gridnav_arena_render(int64_t n, const int64_t *idx, int64_t S, const double *px, const double *py,
                          const uint8_t *alive, const double *ax, const double *ay, int64_t astride,
                          int64_t size, double scale, double rr, int64_t lo, int64_t hi,
                          uint8_t *out, int64_t out_stride, int64_t by_arena)
{
    const draw_t d = {size, scale, rr, lo, hi};
    for (int64_t i = 0; i < n; i++) {
        const int64_t k = idx ? idx[i] : i;
        draw_frame(out + (by_arena ? k : i) * out_stride, &d, S, px + k * S, py + k * S, alive + k * S,
                   ax[k * astride], ay[k * astride]);
    }
}

/* VecArena._advance (with _agent_path and _spawn's placement): `frames` frames of every running
 * arena (done[k] == 0), the agent moving velocity[k] (px a frame) in each, in the seed's order:
 * spawn (when due) -> every obstacle slot moves pos += vel * dt -> the agent moves unless the move
 * would take it out of [lo_a, hi_a] on an axis (then it stays for the rest of the frames) -> a live
 * obstacle whose centre left [0, size] is deleted, the others are tested for a collision,
 * (x - ax)^2 + (y - ay)^2 <= hit2.  A collision ends the arena (done, collided) and freezes it.
 *
 * The waves: n_waves rows sorted by arena then frame, wave w spawns in arena w_arena[w] before
 * its frame w_frame[w] (unless the arena has ended), at (cx, cy) into the slots w_base[w] + 0..15
 * with velocities w_vx[16 w + i], w_vy[16 w + i].  ran[k]: the frames arena k ran (its collision
 * frame counted; 0 where it had ended).  frames_out (NULL: no frames): frame f of arena k is drawn
 * at frames_out + (k * frames + f) * size^2 after frame f, for every arena running at the start;
 * copy_out (NULL: none) then receives a copy of all of frames_out (VecArena.observe's copy). */
void gridnav_arena_advance(int64_t K, int64_t S, int64_t frames, uint8_t *done, uint8_t *collided,
                           double *agent, const double *velocity,
                           double *restrict px, double *restrict py, double *restrict vx, double *restrict vy,
                           uint8_t *restrict alive, int64_t *ran,
                           int64_t n_waves, const int64_t *w_arena, const int64_t *w_frame, const int64_t *w_base,
                           const double *w_vx, const double *w_vy,
                           double dt, double size, double lo_a, double hi_a, double hit2, double cx, double cy,
                           uint8_t *frames_out, uint8_t *copy_out, int64_t img_size, double scale, double rr,
                           int64_t lo, int64_t hi)
{
    const draw_t d = {img_size, scale, rr, lo, hi};
    const int64_t pixels = img_size * img_size;
    int64_t w = 0;
    for (int64_t k = 0; k < K; k++) {
        if (done[k]) {
            ran[k] = 0;
            if (frames_out && copy_out)
                memcpy(copy_out + k * frames * pixels, frames_out + k * frames * pixels, (size_t)(frames * pixels));
            continue;
        }
        while (w < n_waves && w_arena[w] < k)
            w++;
        double *restrict X = px + k * S, *restrict Y = py + k * S;
        double *restrict VX = vx + k * S, *restrict VY = vy + k * S;
        uint8_t *restrict A = alive + k * S;
        double x = agent[2 * k], y = agent[2 * k + 1];
        const double ux = velocity[2 * k], uy = velocity[2 * k + 1];
        int refused = 0;
        int64_t hit_frame = -1;
        for (int64_t f = 0; f < frames; f++) {
            uint8_t *img = frames_out ? frames_out + (k * frames + f) * pixels : NULL;
            if (hit_frame >= 0) {              /* ended in this step: frozen as it ended */
                if (img) {
                    memcpy(img, img - pixels, (size_t)pixels);
                    if (copy_out)
                        memcpy(copy_out + (img - frames_out), img, (size_t)pixels);
                }
                continue;
            }
            while (w < n_waves && w_arena[w] == k && w_frame[w] == f) {   /* VecArena._spawn */
                const int64_t base = w_base[w];
                for (int i = 0; i < WAVE; i++) {
                    X[base + i] = cx;
                    Y[base + i] = cy;
                    VX[base + i] = w_vx[WAVE * w + i];
                    VY[base + i] = w_vy[WAVE * w + i];
                    A[base + i] = 1;
                }
                w++;
            }
            move_slots(X, VX, S, dt);          /* every slot, as numpy adds vel * dt to all */
            move_slots(Y, VY, S, dt);
            if (!refused) {                    /* VecArena._agent_path */
                const double nx = x + ux, ny = y + uy;
                if (nx >= lo_a && ny >= lo_a && nx <= hi_a && ny <= hi_a) {
                    x = nx;
                    y = ny;
                } else {
                    refused = 1;
                }
            }
            int hit = 0;
            for (int64_t s = next_live(A, 0, S); s < S; s = next_live(A, s + 1, S)) {
                const double ox = X[s], oy = Y[s];
                if (ox < 0.0 || oy < 0.0 || ox > size || oy > size) {
                    A[s] = 0;
                    continue;
                }
                const double dx = ox - x, dy = oy - y;
                if (dx * dx + dy * dy <= hit2)
                    hit = 1;
            }
            if (hit) {
                hit_frame = f;
                collided[k] = 1;
                done[k] = 1;
            }
            if (img) {
                draw_frame(img, &d, S, X, Y, A, x, y);
                if (copy_out)
                    memcpy(copy_out + (img - frames_out), img, (size_t)pixels);
            }
        }
        while (w < n_waves && w_arena[w] == k)     /* waves after a collision do not spawn */
            w++;
        ran[k] = hit_frame >= 0 ? hit_frame + 1 : frames;
        agent[2 * k] = x;
        agent[2 * k + 1] = y;
    }
}

/* The beam loop's culling (no result depends on it): an angle within 0.0015 rad of atan2(y, x)
 * (Rajan et al., "Efficient approximations for the arctangent function", 2006), and the margin
 * added to each side of the beams an obstacle may meet.  A beam CULL_MARGIN or more outside the
 * exact cone misses the obstacle by far more than any rounding of the per-pair test. */
#define CULL_MARGIN 0.01
#define PI 3.141592653589793

static inline double rough_atan2(double y, double x)
{
    const double ax = fabs(x), ay = fabs(y);
    const double mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
    if (!(mx > 0.0))
        return 0.0;
    const double a = mn / mx;
    double r = (PI / 4.0) * a - a * (a - 1.0) * (0.2447 + 0.0663 * a);
    if (ay > ax)
        r = PI / 2.0 - r;
    if (x < 0.0)
        r = PI - r;
    return y < 0.0 ? -r : r;
}

/* VecArena.scan's per-pair test of beam j on an obstacle at (dx, dy), d2 = dx^2 + dy^2: a hit where
 * perp2 = d2 - b^2 <= r2 and b + sqrt(r2 - perp2) > 0, at max(b - sqrt(r2 - perp2), 0). */
static inline void try_beam(double *ranges, int64_t j, double bx, double by, double dx, double dy, double d2,
                            double r2)
{
    const double b = dx * bx + dy * by;
    const double perp2 = d2 - b * b;
    if (perp2 <= r2) {
        const double half = sqrt(r2 - perp2);
        if (b + half > 0) {
            double dist = b - half;
            dist = dist >= 0.0 ? dist : 0.0;
            if (dist < ranges[j])
                ranges[j] = dist;
        }
    }
}

/* VecArena.scan: the laser ranges of the n arenas idx (NULL: 0..n-1), / max_range, as float32 at
 * out + (by_arena ? idx[i] : i) * stride; with shift > 0 the `shift` rows of B floats there move
 * down one row first (the scan stack of VecArena._step).  The live obstacles within range (d2 <= near2)
 * are tried with the per-pair arithmetic of VecArena.scan on the beams near their bearing (every
 * beam for one closer than 2 radius): the minimum over all beams and obstacles it tests is the
 * same as trying every beam on every obstacle (the others cannot meet it). */
void gridnav_arena_scan(int64_t n, const int64_t *idx, int64_t S, int64_t B,
                        const double *px, const double *py, const uint8_t *alive, const double *agent,
                        const double *dirs, const double *wall, const double *wall_div, const double *wall_inf,
                        double max_range, double near2, double r2, float *out, int64_t stride, int64_t shift,
                        int64_t by_arena)
{
    double ranges[B], bx[B], by[B];
    const double radius = sqrt(r2), close2 = 4.0 * r2, per_rad = (double)B / (2.0 * PI);
    for (int64_t j = 0; j < B; j++) {
        bx[j] = dirs[2 * j];
        by[j] = dirs[2 * j + 1];
    }
    for (int64_t i = 0; i < n; i++) {
        const int64_t k = idx ? idx[i] : i;
        const double ax = agent[2 * k], ay = agent[2 * k + 1];
        for (int64_t j = 0; j < B; j++) {
            const double tx = (wall[j] - ax) / wall_div[j] + wall_inf[j];
            const double ty = (wall[B + j] - ay) / wall_div[B + j] + wall_inf[B + j];
            double r = tx <= ty ? tx : ty;
            ranges[j] = r <= max_range ? r : max_range;
        }
        const double *X = px + k * S, *Y = py + k * S;
        const uint8_t *A = alive + k * S;
        for (int64_t s = next_live(A, 0, S); s < S; s = next_live(A, s + 1, S)) {
            const double dx = X[s] - ax, dy = Y[s] - ay;
            const double d2 = dx * dx + dy * dy;
            if (!(d2 <= near2))
                continue;
            int64_t lo = 0, hi = B - 1;
            if (d2 >= close2) {            /* the beams within asin(r / d) <= pi/2 r / d of the bearing */
                const double half = (PI / 2.0) * radius / sqrt(d2) + CULL_MARGIN;
                const double bearing = rough_atan2(-dy, dx);       /* REP 103: y up */
                const int64_t l = -floor_int(-(bearing - half) * per_rad);   /* ceil */
                const int64_t h = floor_int((bearing + half) * per_rad);
                if (h - l + 1 < B) {
                    lo = l;
                    hi = h;
                }
            }
            for (int64_t j = lo; j <= hi; j++) {
                const int64_t jj = j < 0 ? j + B : j >= B ? j - B : j;
                try_beam(ranges, jj, bx[jj], by[jj], dx, dy, d2, r2);
            }
        }
        float *o = out + (by_arena ? k : i) * stride;
        if (shift > 0)
            memmove(o + B, o, (size_t)(shift * B) * sizeof(float));
        for (int64_t j = 0; j < B; j++)
            o[j] = (float)(ranges[j] / max_range);
    }
}

/* VecArena.state: per arena the agent's position / size, then the `kk` (<= nearest) nearest live
 * obstacles (squared centre distance, ties to the lowest slot as numpy's stable argsort and
 * argmin) as relative position / size, velocity / speed and a presence flag 1; the rows after
 * them stay 0.  out: (K, 2 + 5 nearest) float32. */
void gridnav_arena_state(int64_t K, int64_t S, int64_t nearest, int64_t kk,
                         const double *px, const double *py, const double *vx, const double *vy,
                         const uint8_t *alive, const double *agent, double size, double speed, float *out)
{
    const int64_t width = 2 + 5 * nearest;
    double best[kk > 0 ? kk : 1];
    int64_t slot[kk > 0 ? kk : 1];
    for (int64_t k = 0; k < K; k++) {
        const double ax = agent[2 * k], ay = agent[2 * k + 1];
        const double *X = px + k * S, *Y = py + k * S;
        const uint8_t *A = alive + k * S;
        int64_t m = 0;
        for (int64_t s = next_live(A, 0, S); s < S; s = next_live(A, s + 1, S)) {
            const double dx = X[s] - ax, dy = Y[s] - ay;
            const double d2 = dx * dx + dy * dy;
            if (!(d2 < INFINITY))       /* not finite: not present, as numpy's isfinite */
                continue;
            if (m == kk && (kk == 0 || !(d2 < best[kk - 1])))
                continue;
            int64_t p = m < kk ? m++ : kk - 1;
            while (p > 0 && best[p - 1] > d2) {
                best[p] = best[p - 1];
                slot[p] = slot[p - 1];
                p--;
            }
            best[p] = d2;
            slot[p] = s;
        }
        float *o = out + k * width;
        memset(o, 0, (size_t)width * sizeof(float));
        o[0] = (float)(ax / size);
        o[1] = (float)(ay / size);
        for (int64_t j = 0; j < m; j++) {
            const int64_t s = k * S + slot[j];
            float *f = o + 2 + 5 * j;
            f[0] = (float)((px[s] - ax) / size);
            f[1] = (float)((py[s] - ay) / size);
            f[2] = (float)(vx[s] / speed);
            f[3] = (float)(vy[s] / speed);
            f[4] = 1.0f;
        }
    }
}
