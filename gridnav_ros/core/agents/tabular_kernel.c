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

/* The compiled tabular kernel: whole episodes of a tabular agent in a grid world.
 *
 * gridnav_ros/core/tabular_kernel.py compiles this file with the system's C compiler
 * at first use (plain C99, no Python headers), caches the shared library and calls it
 * through ctypes.  Every function mirrors a Python one of gridnav_ros.core (named in its
 * comment), with the same floating-point operations in the same order, and draws from
 * the caller's numpy generators through their bit generators (numpy's bitgen_t): the
 * draws below reproduce numpy's Generator.random() and Generator.integers(0, n) exactly
 * (numpy/random/src/distributions/distributions.c: random_bounded_uint64_fill, Lemire's
 * method).  Compile with -ffp-contract=off: a fused multiply-add would round differently.
 *
 * Arrays are C-contiguous: int64 (int64_t), float64 (double), bool (uint8_t, 0 or 1).
 */

#include <stdint.h>

typedef struct bitgen {     /* numpy/random/bitgen.h */
    void *state;
    uint64_t (*next_uint64)(void *st);
    uint32_t (*next_uint32)(void *st);
    double (*next_double)(void *st);
    uint64_t (*next_raw)(void *st);
} bitgen_t;

enum { OK = 0, NAN_ROW = 1 };
enum { EVENT_COLLISION = 1 };

/* Generator.random() */
static inline double uniform(bitgen_t *g) { return g->next_double(g->state); }

/* Generator.integers(0, high): random_bounded_uint64_fill with rng = high - 1, one value. */
static int64_t below(bitgen_t *g, int64_t high)
{
    const uint64_t rng = (uint64_t)(high - 1);
    if (rng == 0)
        return 0;
    if (rng <= 0xFFFFFFFFULL) {
        if (rng == 0xFFFFFFFFULL)
            return (int64_t)g->next_uint32(g->state);
        const uint32_t excl = (uint32_t)rng + 1U;
        uint64_t m = (uint64_t)g->next_uint32(g->state) * excl;
        uint32_t leftover = (uint32_t)(m & 0xFFFFFFFFULL);
        if (leftover < excl) {
            const uint32_t threshold = (UINT32_MAX - (uint32_t)rng) % excl;
            while (leftover < threshold) {
                m = (uint64_t)g->next_uint32(g->state) * excl;
                leftover = (uint32_t)(m & 0xFFFFFFFFULL);
            }
        }
        return (int64_t)(m >> 32);
    }
    if (rng == 0xFFFFFFFFFFFFFFFFULL)
        return (int64_t)g->next_uint64(g->state);
    const uint64_t excl = rng + 1;
    __uint128_t m = (__uint128_t)g->next_uint64(g->state) * excl;
    uint64_t leftover = (uint64_t)m;
    if (leftover < excl) {
        const uint64_t threshold = (UINT64_MAX - rng) % excl;
        while (leftover < threshold) {
            m = (__uint128_t)g->next_uint64(g->state) * excl;
            leftover = (uint64_t)m;
        }
    }
    return (int64_t)(m >> 64);
}

/* Q[s].max(): NaN if the row holds one (as numpy's). */
static double row_max(const double *Q, int64_t n_a, int64_t s)
{
    const double *q = Q + s * n_a;
    double m = q[0];
    for (int64_t a = 1; a < n_a; a++) {
        const double v = q[a];
        if (v > m || v != v)
            m = v;
        if (m != m)
            break;
    }
    return m;
}

/* agents.argmax_random of row s: one draw only on a tie; a row holding NaN has no greedy action. */
static int64_t argmax_random(const double *Q, int64_t n_a, int64_t s, bitgen_t *rng, int *status)
{
    const double *q = Q + s * n_a;
    const double m = row_max(Q, n_a, s);
    if (m != m) {
        *status = NAN_ROW;
        return 0;
    }
    int64_t count = 0, first = 0;
    for (int64_t a = 0; a < n_a; a++)
        if (q[a] == m) {
            if (count == 0)
                first = a;
            count++;
        }
    if (count == 1)
        return first;
    int64_t k = below(rng, count);
    for (int64_t a = 0; a < n_a; a++)
        if (q[a] == m) {
            if (k == 0)
                return a;
            k--;
        }
    return first;
}

/* TabularAgent.act: the ε test first, then a random move or the greedy one (a tie break). */
static int64_t act(const double *Q, int64_t n_a, int64_t s, bitgen_t *rng, double epsilon, int random_agent,
                   int *status)
{
    if (random_agent)
        return below(rng, n_a);
    if (uniform(rng) < epsilon)
        return below(rng, n_a);
    return argmax_random(Q, n_a, s, rng, status);
}

/* The Dyna-Q model of tabular_kernel.KernelModel (agents.DynaModel in arrays). */
typedef struct {
    int64_t *index, *sa, *s2;
    double *r;
    uint8_t *done;
    int64_t *nkeys, *ks2;
    double *kr;
    uint8_t *kdone;
    int64_t *kc, *count;
    int64_t width;
} model_t;

/* DynaModel.feed: a new pair gets the next slot; a seen outcome's count grows, a new one is appended. */
static void feed(model_t *m, int64_t n_a, int64_t s, int64_t a, double r, int64_t s2, uint8_t done)
{
    const int64_t sa = s * n_a + a;
    int64_t slot = m->index[sa];
    if (slot < 0) {
        slot = m->count[0]++;
        m->index[sa] = slot;
        m->sa[slot] = sa;
        m->s2[slot] = s2;
        m->r[slot] = r;
        m->done[slot] = done;
        m->nkeys[slot] = 1;
        m->ks2[slot * m->width] = s2;
        m->kr[slot * m->width] = r;
        m->kdone[slot * m->width] = done;
        m->kc[slot * m->width] = 1;
        return;
    }
    const int64_t nk = m->nkeys[slot], row = slot * m->width;
    for (int64_t k = 0; k < nk; k++)
        if (m->ks2[row + k] == s2 && m->kr[row + k] == r && m->kdone[row + k] == done) {
            m->kc[row + k]++;
            return;
        }
    m->ks2[row + nk] = s2;
    m->kr[row + nk] = r;
    m->kdone[row + nk] = done;
    m->kc[row + nk] = 1;
    m->nkeys[slot] = nk + 1;
}

/* rng.choice(len(keys), p=w / w.sum()) over a pair's outcome counts: numpy's arithmetic and one draw. */
static int64_t choose_outcome(const model_t *m, int64_t slot, double *cdf, bitgen_t *rng)
{
    const int64_t nk = m->nkeys[slot], row = slot * m->width;
    double total = 0.0, c = 0.0;
    for (int64_t k = 0; k < nk; k++)
        total += (double)m->kc[row + k];
    for (int64_t k = 0; k < nk; k++) {
        const double p = (double)m->kc[row + k] / total;
        c = k == 0 ? p : c + p;
        cdf[k] = c;
    }
    const double last = cdf[nk - 1], u = uniform(rng);
    int64_t idx = 0;
    for (int64_t k = 0; k < nk; k++)
        if (cdf[k] / last <= u)
            idx++;
    return idx;
}

/* Scratch of one planning batch. */
typedef struct {
    double *cdf;
    int64_t *slots, *b_s, *b_a;
    double *b_new;
} scratch_t;

/* TabularAgent.plan: sample n pairs (all slots first), then the updates in either order. */
static void plan(double *Q, int64_t n_a, bitgen_t *rng, double alpha, double gamma, int64_t n, int sequential,
                 const model_t *m, scratch_t *w)
{
    for (int64_t i = 0; i < n; i++)
        w->slots[i] = below(rng, m->count[0]);
    for (int64_t i = 0; i < n; i++) {
        const int64_t slot = w->slots[i], sa = m->sa[slot], ps = sa / n_a, pa = sa % n_a;
        int64_t ps2;
        double pr;
        uint8_t pd;
        if (m->nkeys[slot] > 1) {
            const int64_t k = choose_outcome(m, slot, w->cdf, rng), at = slot * m->width + k;
            ps2 = m->ks2[at];
            pr = m->kr[at];
            pd = m->kdone[at];
        } else {
            ps2 = m->s2[slot];
            pr = m->r[slot];
            pd = m->done[slot];
        }
        const double nxt = pd ? 0.0 : row_max(Q, n_a, ps2);
        if (sequential) {
            const double delta = pr + gamma * nxt - Q[ps * n_a + pa];
            Q[ps * n_a + pa] += alpha * delta;
        } else {    /* every target from the table before the batch; written in draw order (the last draw wins) */
            const double old = Q[ps * n_a + pa];
            w->b_s[i] = ps;
            w->b_a[i] = pa;
            w->b_new[i] = old + alpha * (pr + gamma * nxt - old);
        }
    }
    if (!sequential)
        for (int64_t i = 0; i < n; i++)
            Q[w->b_s[i] * n_a + w->b_a[i]] = w->b_new[i];
}

/* One episode of train.run_episode; algo: 0 random, 1 Q-learning / Dyna-Q, 2 SARSA.
 *
 * out_* are the world's outcome table (S, A, K); result receives steps, collisions, the last event,
 * terminated, the start and the last state, and *ret the episode's return.  Returns OK or NAN_ROW.
 */
int gridnav_episode(double *Q, int64_t n_a, bitgen_t *rng, bitgen_t *wrng, int64_t algo, double epsilon,
                    double alpha, double gamma, int64_t n_planning, int64_t sequential,
                    const int64_t *nout, const int64_t *out_s2, const double *out_r, const uint8_t *out_term,
                    const int64_t *out_event, const double *cum, int64_t width,
                    int64_t random_start, const int64_t *starts, int64_t n_starts, int64_t start_state,
                    int64_t max_steps,
                    int64_t *index, int64_t *msa, int64_t *ms2, double *mr, uint8_t *mdone, int64_t *nkeys,
                    int64_t *ks2, double *kr, uint8_t *kdone, int64_t *kc, int64_t *count, int64_t model_width,
                    double *cdf, int64_t *slots, int64_t *b_s, int64_t *b_a, double *b_new,
                    int64_t *result, double *ret)
{
    model_t m = {index, msa, ms2, mr, mdone, nkeys, ks2, kr, kdone, kc, count, model_width};
    scratch_t w = {cdf, slots, b_s, b_a, b_new};
    const int random_agent = algo == 0;
    int status = OK;
    int64_t s = random_start ? starts[below(wrng, n_starts)] : start_state;
    const int64_t start = s;
    int64_t steps = 0, collisions = 0, next_a = -1, event = 0;
    uint8_t term = 0;
    double total = 0.0;
    for (;;) {
        int64_t a;
        if (next_a >= 0) {
            a = next_a;
            next_a = -1;
        } else {
            a = act(Q, n_a, s, rng, epsilon, random_agent, &status);
            if (status != OK)
                return status;
        }
        const int64_t at = s * n_a + a, n = nout[at];
        int64_t k = 0;
        if (n > 1) {    /* np.searchsorted(cum, u, side="right") */
            const double u = uniform(wrng);
            while (k < n && cum[at * width + k] <= u)
                k++;
        }
        const int64_t s2 = out_s2[at * width + k];
        const double r = out_r[at * width + k];
        term = out_term[at * width + k];
        event = out_event[at * width + k];
        steps++;
        const int trunc = !term && max_steps >= 0 && steps >= max_steps;
        if (algo == 2) {
            double nxt = 0.0;
            if (!term) {    /* on-policy: the next action is chosen before the update */
                const int64_t a2 = act(Q, n_a, s2, rng, epsilon, random_agent, &status);
                if (status != OK)
                    return status;
                next_a = trunc ? -1 : a2;
                nxt = Q[s2 * n_a + a2];
            }
            const double delta = r + gamma * nxt - Q[at];
            Q[at] += alpha * delta;
        } else if (algo == 1) {
            const double nxt = term ? 0.0 : row_max(Q, n_a, s2);
            const double delta = r + gamma * nxt - Q[at];
            Q[at] += alpha * delta;
            if (n_planning > 0) {
                feed(&m, n_a, s, a, r, s2, term);
                plan(Q, n_a, rng, alpha, gamma, n_planning, (int)sequential, &m, &w);
            }
        }
        total += r;
        if (event == EVENT_COLLISION)
            collisions++;
        s = s2;
        if (term || trunc)
            break;
    }
    result[0] = steps;
    result[1] = collisions;
    result[2] = event;
    result[3] = term ? 1 : 0;
    result[4] = start;
    result[5] = s;
    *ret = total;
    return OK;
}

/* mdp.greedy_path_length (first-max ties as np.argmax, the most likely outcome); -1 for None. */
int64_t gridnav_greedy_path(const double *Q, int64_t n_a, int64_t start, const double *prob,
                            const int64_t *next_state, const uint8_t *terminal, int64_t width,
                            const uint8_t *is_goal, int64_t max_steps, uint8_t *visited, int64_t n_states)
{
    for (int64_t i = 0; i < n_states; i++)
        visited[i] = 0;
    int64_t s = start;
    visited[s] = 1;
    for (int64_t step = 1; step <= max_steps; step++) {
        const double *q = Q + s * n_a;
        int64_t a = 0;      /* np.argmax: the first largest entry, or the first NaN */
        if (q[0] == q[0])
            for (int64_t b = 1; b < n_a; b++) {
                if (q[b] != q[b]) {
                    a = b;
                    break;
                }
                if (q[b] > q[a])
                    a = b;
            }
        const int64_t at = (s * n_a + a) * width;
        int64_t k = 0;
        for (int64_t j = 1; j < width; j++)
            if (prob[at + j] > prob[at + k])
                k = j;
        const uint8_t done = terminal[at + k];
        s = next_state[at + k];
        if (done)
            return is_goal[s] ? step : -1;
        if (visited[s])
            return -1;
        visited[s] = 1;
    }
    return -1;
}
