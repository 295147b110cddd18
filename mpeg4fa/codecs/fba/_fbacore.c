/* The compiled FAP-stream core: the FBA adaptive arithmetic coder (fba.md s7) and the hot loops around it.
 *
 * This is a second implementation of parts of mpeg4fa/codecs/fba/ (arith.py, models.py, fast_planes.py,
 * encoder._PLevels, layout.apply_p_levels, planes.frames_from_planes), which stay the readable reference;
 * core.py chooses between the two (MPEG4FA_PURE=1 forces the Python one) and tests/fba/test_core.py checks
 * them against each other bit for bit (spec_notes.md, "Compiled FAP core").
 *
 *   Model           models.FenwickModel's counts: the adaptive counts of one P-plane symbol ([VE] update,
 *                   [VD] init_arith), with block sums and the sum below the last symbol, for a walk.
 *   decode_segment  arith.decode_segment: [VD] decoder_reset, decode_a_symbol, bit_out_psc_layer, and the
 *                   true end of the segment ([VB] adjust_bits without its stuffing blind spot).
 *   encode_segment  arith.encode_segment: [VE] AR_Encode, bit_opp_bits, bit_in_psc_layer, encoder_flush.
 *   decode_p_run    fast_planes.FastPPlanes._fast_p_plane for a run of P planes (14496-2 s6.2.10
 *                   fba_object_plane_header, decode_pfap; dequantisation and prediction).
 *   p_levels        encoder._PLevels: the P-plane quantiser ([VE] quant of the difference to the state).
 *   apply_p_levels  layout.apply_p_levels: a P plane's levels applied to the state.
 *   frames_from_rows  planes.frames_from_planes: the per-plane states on the frame grid (unsent FAPs held
 *                   or dropped, [VF] interpolateLR).
 *
 * Both coders renormalise in two batches, as arith.py does (the same bits as the reference routines' one
 * bit at a time, tested).  Errors are raised with the exception classes core.py
 * registers (_configure), with the same messages and bit offsets as arith.py; anything else unusual goes
 * back to the Python code.  All arithmetic is on integers: register values stay within 0..65535 and
 * length * count below 2**32 (counts <= 16383, length <= 65536), int64_t wherever a product could be
 * larger.  Every read of the input is bounds-checked against both nbits and the buffer's length; bits past
 * nbits read as 0, as in arith.py.  tests/fba/test_core_sanitizer.py runs it under ASan and UBSan.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#define TOP 65535
#define Q1 16384
#define Q2 32768
#define Q3 49152
#define MAX_FREQUENCY 16383
#define ZERO_RUN_LIMIT 22
#define LOOKAHEAD_BITS 14
#define MAX_UNIFORM Q1 /* an I-plane model is its size, at most Q1 (arith.MAX_UNIFORM): no empty interval */

static PyObject *EndOfStream_cls; /* mpeg4fa.bits.EndOfStream */
static PyObject *StuffingError_cls; /* arith.StuffingError */
static PyObject *UsageError_cls; /* mpeg4fa.errors.UsageError */

/* Division by a model's total without a divide instruction: floor(n / d) = (n * RECIPROCAL[d]) >> 64 with
 * RECIPROCAL[d] = ceil(2**64 / d), exact for every n, d < 2**32 (Lemire, Kaser and Kurz 2019, "Faster remainder
 * by direct computation", Theorem 1 with F = 64, N = 32).  The coder's totals are 1..Q1 (adaptive models stop
 * at MAX_FREQUENCY, uniform ones at MAX_UNIFORM; a model of exactly MAX_FREQUENCY symbols, which no stream's
 * range gives, still counts 16383 after its halving and grows past it, as [VE] update's equality test does:
 * muldiv and cum_count then divide plainly) and its products length * count below 2**31; the P-plane
 * quantiser's steps are QP x fap_quant (quant_level).  d = 1 has no
 * 64-bit reciprocal and divides nothing.  The load is off the coder's chain of dependent steps (the total is
 * known before the interval is), where a divide instruction stood twice a symbol. */
static uint64_t RECIPROCAL[Q1 + 1];

/* The high 64 bits of a * b in 32-bit halves: where the compiler has no 128-bit integers (32-bit targets);
 * division_misses checks it against them where it has. */
static inline uint64_t mul_high_halves(uint64_t a, uint64_t b) {
    uint64_t a_lo = (uint32_t)a, a_hi = a >> 32, b_lo = (uint32_t)b, b_hi = b >> 32;
    uint64_t p0 = a_lo * b_lo, p1 = a_lo * b_hi, p2 = a_hi * b_lo, p3 = a_hi * b_hi;
    uint64_t mid = (p0 >> 32) + (uint32_t)p1 + (uint32_t)p2;
    return p3 + (p1 >> 32) + (p2 >> 32) + (mid >> 32);
}

static inline uint64_t mul_high(uint64_t a, uint64_t b) {
#ifdef __SIZEOF_INT128__
    return (uint64_t)(((unsigned __int128)a * b) >> 64);
#else
    return mul_high_halves(a, b);
#endif
}

/* a * b / c, truncating, for the coder's operands (a, b >= 0, c >= 1; a <= 65536, the register length or
 * offset): by RECIPROCAL when c <= Q1 and the product fits in 32 bits, as it always does for the coder's
 * models; 32-bit division otherwise where the product fits, 64-bit division beyond. */
static inline int64_t muldiv(int64_t a, int64_t b, int64_t c) {
    if (a >= 0 && a <= 65536 && b >= 0 && b <= 65535 && c <= 0xFFFFFFFF) {
        uint32_t n = (uint32_t)a * (uint32_t)b;
        if (c >= 2 && c <= Q1) return (int64_t)mul_high(n, RECIPROCAL[c]);
        return (int64_t)(n / (uint32_t)c);
    }
    return a * b / c;
}

/* The interval a coder narrows to: low + length * c / total, less 1 for c_high ([VE] AR_Encode, [VD]
 * decode_a_symbol).  A model's total is 2..Q1 but for a one-symbol model (or one of MAX_FREQUENCY symbols
 * after its halving): then one test covers both products' muldiv conditions (c <= total). */
static inline void narrow(int64_t low, int64_t length, int64_t c_low, int64_t c_high, int64_t total, uint32_t *lo,
                          uint32_t *hi) {
    if (total >= 2 && total <= Q1 && length >= 0 && length <= 65536) {
        uint64_t r = RECIPROCAL[total];
        *hi = (uint32_t)(low - 1 + (int64_t)mul_high((uint64_t)(length * c_high), r));
        *lo = (uint32_t)(low + (int64_t)mul_high((uint64_t)(length * c_low), r));
    } else {
        *hi = (uint32_t)(low - 1 + muldiv(length, c_high, total));
        *lo = (uint32_t)(low + muldiv(length, c_low, total));
    }
}

/* The decoder's other division, by the register length, which after the first symbol always exceeds Q1 (the
 * renormalisation leaves more than a quarter): floor(n / d) = (n * RECIPROCAL_LENGTH[d]) >> 46 with
 * RECIPROCAL_LENGTH[d] = ceil(2**46 / d), exact for n < 2**30 and d <= 2**16 (the same theorem with N = 30,
 * L = 16), and below 2**32 for d > Q1, so that the product fits in 64 bits. */
#define LENGTH_SHIFT 46
static uint32_t RECIPROCAL_LENGTH[TOP + 2];

static void reciprocals_init(void) {
    for (uint64_t d = 2; d <= Q1; d++) RECIPROCAL[d] = UINT64_MAX / d + 1;
    for (uint64_t d = Q1 + 1; d <= TOP + 1; d++)
        RECIPROCAL_LENGTH[d] = (uint32_t)(((UINT64_C(1) << LENGTH_SHIFT) + d - 1) / d);
}

/* (offset * total - 1) / length: the decoder's cumulative count (offset = code - low + 1 >= 1). */
static inline int64_t cum_count(int64_t offset, int64_t total, int64_t length) {
    if (offset >= 1 && offset <= 65536 && total <= Q1) {
        uint64_t n = (uint64_t)offset * (uint64_t)total - 1; /* < 2**30 */
        if (length > Q1 && length <= TOP + 1) return (int64_t)((n * RECIPROCAL_LENGTH[length]) >> LENGTH_SHIFT);
        return (int64_t)((uint32_t)n / (uint32_t)length);
    }
    return (offset * total - 1) / length;
}

/* x's bits, for x < 2**31 (the coder's registers, model sizes): no test for 0, whose count is taken from 1 */
static inline int bit_length(uint32_t x) { return 31 - __builtin_clz((x << 1) | 1); }

/* E3's doublings after E1/E2's (low < Q2 <= high), which apply while low >= Q1 and high < Q3: the leading
 * 1s of low and 0s of high below their top bits, the fewer of the two; 0 where E3 does not apply.  Masks,
 * not a branch or a conditional expression (which gcc made a branch: a mispredicted one on the decoder's
 * chain of dependent steps, half a symbol in cachegrind's branch model), since whether it applies is the
 * data's. */
static inline int straddle_doublings(uint32_t low, uint32_t high) {
    int ones = 15 - bit_length(~low & 0x7FFF), zeros = 15 - bit_length(high & 0x7FFF);
    int fewer = zeros ^ ((ones ^ zeros) & -(ones < zeros));
    return fewer & -((low >= Q1) & (high < Q3));
}

/* ---- Model: the counts of models.FenwickModel, kept for a walk from the last symbol ---------------------- */

/* FAP levels move little from plane to plane, so the symbol a P-plane model codes is mostly the last one or
 * its neighbour (the 66-FAP corpus: 79 % within 2 of the last, 91 % within 4).  A Model therefore keeps
 * sum(freq[:hit]) of the last symbol looked up, exact at all times, and reaches the next by walking the
 * counts from there: repeats cost nothing, a neighbour one step, and counting a symbol is three increments.
 * A symbol more than WALK_LIMIT away is found through block sums (a block holds 2**shift counts, about the
 * square root of n), so no symbol costs more than about 2 sqrt(n) steps (n <= MAX_FREQUENCY). */
#define WALK_LIMIT 8
/* Both coders' model steps take the symbols within WINDOW of the last (87 % of the 66-FAP corpus' P-plane
 * symbols, 86 % of the typical VTTS streams') with no data-dependent branch; freq has WINDOW zero counts
 * before its first and after its last, so that the window never reads outside the allocation. */
#define WINDOW 3

typedef struct {
    PyObject_HEAD
    Py_ssize_t n;  /* symbols */
    int32_t total; /* == cumul[0] */
    int shift;     /* a block holds 2**shift symbols */
    Py_ssize_t blocks;
    int32_t *freq;  /* n counts (WINDOW zeros on each side) */
    int32_t *block; /* block[b] = sum(freq[b << shift .. (b + 1) << shift)) */
    Py_ssize_t hit; /* the last symbol looked up (0 at first) ... */
    int32_t hit_below; /* ... and sum(freq[:hit]), kept exact by every change of the counts */
    int repeats; /* decode_core's hint: how often (up to 2) the last symbol came again in a row */
} ModelObject;

static PyTypeObject ModelType;

static void model_build_blocks(ModelObject *m) {
    for (Py_ssize_t b = 0; b < m->blocks; b++) m->block[b] = 0;
    for (Py_ssize_t i = 0; i < m->n; i++) m->block[i >> m->shift] += m->freq[i];
}

/* sum(freq[:count]), through the blocks */
static int32_t model_prefix(const ModelObject *m, Py_ssize_t count) {
    int32_t total = 0;
    Py_ssize_t b = count >> m->shift;
    for (Py_ssize_t j = 0; j < b; j++) total += m->block[j];
    for (Py_ssize_t i = b << m->shift; i < count; i++) total += m->freq[i];
    return total;
}

/* The symbol s with prefix(s) < t <= prefix(s + 1), for 1 <= t <= total; *below = prefix(s).  The blocks sum
 * to total >= t and the counts of the block found to at least what is left, so neither scan passes the end. */
static Py_ssize_t model_search(const ModelObject *m, int32_t t, int32_t *below) {
    int32_t sum = 0;
    Py_ssize_t b = 0;
    while (sum + m->block[b] < t) sum += m->block[b++];
    Py_ssize_t s = b << m->shift;
    while (sum + m->freq[s] < t) sum += m->freq[s++];
    *below = sum;
    return s;
}

/* [VE] update's halving, when the total has reached MAX_FREQUENCY: every count to (count + 1) // 2. */
static void model_halve(ModelObject *m) {
    int32_t total = 0;
    for (Py_ssize_t i = 0; i < m->n; i++) {
        m->freq[i] = (m->freq[i] + 1) >> 1;
        total += m->freq[i];
    }
    m->total = total;
    model_build_blocks(m);
    m->hit_below = model_prefix(m, m->hit);
}

/* [VE] update: halve every count when the total has reached MAX_FREQUENCY, then count the symbol.  The
 * coders count the symbol just looked up (hit), whose own count does not change the sum below it. */
static inline void model_update(ModelObject *m, Py_ssize_t symbol) {
    if (m->total == MAX_FREQUENCY) model_halve(m);
    m->freq[symbol] += 1;
    m->block[symbol >> m->shift] += 1;
    m->total += 1;
    if (symbol < m->hit) m->hit_below += 1;
}

/* The coders' steps.  prefix(s): within WINDOW of the last symbol the counts between summed under masks,
 * else a walk from it when s is near, else the block sums; s becomes hit. */
static inline int32_t model_below(ModelObject *m, Py_ssize_t s) {
    Py_ssize_t h = m->hit, d = s - h;
    int32_t below = m->hit_below;
    if (d >= -WINDOW && d <= WINDOW) { /* near: the counts between, summed under masks (no branch on d) */
        const int32_t *f = m->freq + h; /* the zero guards allow every read */
        int32_t up = 0, down = 0;
        for (int i = 0; i < WINDOW; i++) {
            up += f[i] & -(int32_t)(i < d);
            down += f[-1 - i] & -(int32_t)(i < -d);
        }
        below += up - down;
    } else if (s >= h && s - h <= WALK_LIMIT) {
        for (Py_ssize_t i = h; i < s; i++) below += m->freq[i];
    } else if (s < h && h - s <= WALK_LIMIT) {
        for (Py_ssize_t i = s; i < h; i++) below -= m->freq[i];
    } else {
        below = model_prefix(m, s);
    }
    m->hit = s;
    m->hit_below = below;
    return below;
}

/* model_search, walking from the last symbol first (at most WALK_LIMIT steps); the symbol becomes hit.  The
 * walk up stops at the latest at n - 1 (prefix(n) = total >= t), the walk down at 0 (prefix(0) = 0 < t). */
static inline Py_ssize_t model_find_cached(ModelObject *m, int32_t t, int32_t *below) {
    Py_ssize_t s = m->hit;
    int32_t sum = m->hit_below;
    if (t > sum) {
        for (int step = 0; step <= WALK_LIMIT; step++) {
            if (t <= sum + m->freq[s]) goto found;
            sum += m->freq[s++];
        }
    } else {
        for (int step = 0; step < WALK_LIMIT; step++) {
            sum -= m->freq[--s];
            if (sum < t) goto found;
        }
    }
    s = model_search(m, t, &sum);
found:
    m->hit = s;
    m->hit_below = sum;
    *below = sum;
    return s;
}

/* decode_a_symbol's search without its division: with scaled = total * (high - code) and the register length,
 * prefix(s) < t <= prefix(s + 1) for t = total - (offset * total - 1) / length (offset = code - low + 1)
 * holds exactly when prefix(s) * length <= scaled < prefix(s + 1) * length (both sides are integers).  The
 * symbol is found among hit - WINDOW .. hit + WINDOW by counting the prefixes at or below the line, without
 * a branch on the data; -1 when it lies outside (nothing changed).  *below = prefix(s), *above =
 * prefix(s + 1).  The products stay below 2**47 (prefix <= total < 2**31, length <= 2**16). */
static inline Py_ssize_t model_find_window(ModelObject *m, uint64_t scaled, uint64_t length, int32_t *below,
                                           int32_t *above) {
    const int32_t *f = m->freq + m->hit - WINDOW;
    int32_t prefix[2 * WINDOW + 2]; /* prefix[i] = prefix(hit - WINDOW + i); the zero guards repeat prefix(0) */
    prefix[WINDOW] = m->hit_below;
    for (int i = WINDOW; i > 0; i--) prefix[i - 1] = prefix[i] - f[i - 1];
    for (int i = WINDOW; i <= 2 * WINDOW; i++) prefix[i + 1] = prefix[i] + f[i];
    int at_or_below = 0;
    for (int i = 1; i <= 2 * WINDOW; i++) at_or_below += (uint64_t)prefix[i] * length <= scaled;
    if ((uint64_t)prefix[0] * length > scaled || (uint64_t)prefix[2 * WINDOW + 1] * length <= scaled) return -1;
    *below = prefix[at_or_below];
    *above = prefix[at_or_below + 1];
    Py_ssize_t s = m->hit - WINDOW + at_or_below;
    m->hit = s;
    m->hit_below = *below;
    return s;
}

/* Model(n)'s counts: n symbols (1..MAX_FREQUENCY), each counted once. */
static int model_setup(ModelObject *self, Py_ssize_t n) {
    if (n < 1) {
        PyErr_Format(PyExc_ValueError, "a model needs at least one symbol, got %zd", n);
        return -1;
    }
    if (n > MAX_FREQUENCY) { /* its uniform total could never be coded (fba.md s7: Max_frequency) */
        PyErr_Format(PyExc_ValueError, "a model has at most %d symbols, got %zd", MAX_FREQUENCY, n);
        return -1;
    }
    int shift = (bit_length((uint32_t)(n - 1)) + 1) / 2; /* blocks of about sqrt(n) counts */
    Py_ssize_t blocks = ((n - 1) >> shift) + 1;
    /* the counts between their zero guards, then the block sums: one allocation */
    int32_t *freq = PyMem_New(int32_t, n + 2 * WINDOW + blocks);
    if (freq == NULL) { /* nothing kept: the model stays uninitialised */
        PyErr_NoMemory();
        return -1;
    }
    for (int g = 0; g < WINDOW; g++) freq[g] = freq[WINDOW + n + g] = 0;
    freq += WINDOW;
    self->freq = freq;
    self->block = freq + n + WINDOW;
    self->n = n;
    self->total = (int32_t)n;
    self->shift = shift;
    self->blocks = blocks;
    self->hit = 0;
    self->hit_below = 0;
    self->repeats = 0;
    for (Py_ssize_t i = 0; i < n; i++) freq[i] = 1;
    for (Py_ssize_t b = 0; b < blocks; b++) /* counts all 1: a block sums the symbols it holds */
        self->block[b] = (int32_t)((b + 1) << shift <= n ? (Py_ssize_t)1 << shift : n - (b << shift));
    return 0;
}

/* A new Model of n symbols, as Model(n) makes it (i_plane_body makes 73 an I plane). */
static PyObject *model_of_size(Py_ssize_t n) {
    ModelObject *m = (ModelObject *)ModelType.tp_alloc(&ModelType, 0);
    if (m != NULL && model_setup(m, n) < 0) Py_CLEAR(m);
    return (PyObject *)m;
}

static int model_init(ModelObject *self, PyObject *args, PyObject *kwds) {
    static char *kwlist[] = {"n", NULL};
    Py_ssize_t n;
    if (kwds == NULL && PyTuple_GET_SIZE(args) == 1 && PyLong_CheckExact(PyTuple_GET_ITEM(args, 0))) {
        n = PyLong_AsSsize_t(PyTuple_GET_ITEM(args, 0)); /* Model(n), as begin_intra makes 73 an I plane */
        if (n == -1 && PyErr_Occurred()) return -1;
    } else if (!PyArg_ParseTupleAndKeywords(args, kwds, "n", kwlist, &n))
        return -1;
    if (self->freq != NULL) { /* a coder in progress may hold it (segment_models keeps its size) */
        PyErr_SetString(PyExc_TypeError, "a Model cannot be initialised again");
        return -1;
    }
    return model_setup(self, n);
}

static void model_dealloc(ModelObject *self) {
    if (self->freq != NULL) PyMem_Free(self->freq - WINDOW); /* the guards and block sums too */
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int model_symbol_arg(ModelObject *self, PyObject *arg, Py_ssize_t *out) {
    Py_ssize_t s = PyLong_AsSsize_t(arg);
    if (s == -1 && PyErr_Occurred()) return -1;
    if (s < 0 || s >= self->n) {
        PyErr_Format(PyExc_IndexError, "symbol %zd outside the model's 0..%zd", s, self->n - 1);
        return -1;
    }
    *out = s;
    return 0;
}

static int model_cum_arg(ModelObject *self, PyObject *arg, int32_t *t) {
    long cum = PyLong_AsLong(arg);
    if (cum == -1 && PyErr_Occurred()) return -1;
    if (cum < 0 || cum >= self->total) {
        PyErr_Format(PyExc_ValueError, "cumulative count %ld outside 0..%d", cum, (int)self->total - 1);
        return -1;
    }
    *t = self->total - (int32_t)cum; /* cumul[s+1] <= cum < cumul[s]  <=>  prefix(s) < t <= prefix(s+1) */
    return 0;
}

static PyObject *model_bounds(ModelObject *self, PyObject *arg) {
    Py_ssize_t s;
    if (model_symbol_arg(self, arg, &s) < 0) return NULL;
    int32_t high = self->total - model_prefix(self, s);
    return Py_BuildValue("ii", (int)(high - self->freq[s]), (int)high);
}

static PyObject *model_find_bounds(ModelObject *self, PyObject *arg) {
    int32_t t, below;
    if (model_cum_arg(self, arg, &t) < 0) return NULL;
    Py_ssize_t s = model_search(self, t, &below);
    int32_t high = self->total - below;
    return Py_BuildValue("nii", s, (int)(high - self->freq[s]), (int)high);
}

static PyObject *model_find(ModelObject *self, PyObject *arg) {
    int32_t t, below;
    if (model_cum_arg(self, arg, &t) < 0) return NULL;
    return PyLong_FromSsize_t(model_search(self, t, &below));
}

/* code and decode take the coders' own steps (model_below, model_find_cached, model_update), so that tests can
 * drive them symbol by symbol against models.FenwickModel. */
static PyObject *model_code(ModelObject *self, PyObject *arg) {
    Py_ssize_t s;
    if (model_symbol_arg(self, arg, &s) < 0) return NULL;
    int32_t high = self->total - model_below(self, s), low = high - self->freq[s];
    model_update(self, s);
    return Py_BuildValue("ii", (int)low, (int)high);
}

static PyObject *model_decode(ModelObject *self, PyObject *arg) {
    int32_t t, below;
    if (model_cum_arg(self, arg, &t) < 0) return NULL;
    Py_ssize_t s = model_find_cached(self, t, &below);
    int32_t high = self->total - below, low = high - self->freq[s];
    model_update(self, s);
    return Py_BuildValue("nii", s, (int)low, (int)high);
}

static PyObject *model_update_method(ModelObject *self, PyObject *arg) {
    Py_ssize_t s;
    if (model_symbol_arg(self, arg, &s) < 0) return NULL;
    model_update(self, s);
    Py_RETURN_NONE;
}

static PyObject *model_flush(ModelObject *Py_UNUSED(self), PyObject *Py_UNUSED(ignored)) {
    Py_RETURN_NONE; /* nothing waits: the counts, block sums and hit_below are always exact */
}

static PyObject *model_cumul_list(ModelObject *self, PyObject *Py_UNUSED(ignored)) {
    PyObject *out = PyList_New(self->n + 1);
    if (out == NULL) return NULL;
    long running = 0;
    PyObject *zero = PyLong_FromLong(0);
    if (zero == NULL) {
        Py_DECREF(out);
        return NULL;
    }
    PyList_SET_ITEM(out, self->n, zero);
    for (Py_ssize_t i = self->n - 1; i >= 0; i--) {
        running += self->freq[i];
        PyObject *v = PyLong_FromLong(running);
        if (v == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, i, v);
    }
    return out;
}

static PyObject *model_get_n(ModelObject *self, void *Py_UNUSED(closure)) { return PyLong_FromSsize_t(self->n); }

static PyObject *model_get_total(ModelObject *self, void *Py_UNUSED(closure)) {
    return PyLong_FromLong(self->total);
}

static PyObject *model_get_freq(ModelObject *self, void *Py_UNUSED(closure)) {
    PyObject *out = PyList_New(self->n);
    if (out == NULL) return NULL;
    for (Py_ssize_t i = 0; i < self->n; i++) {
        PyObject *v = PyLong_FromLong(self->freq[i]);
        if (v == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, i, v);
    }
    return out;
}

static PyMethodDef model_methods[] = {
    {"bounds", (PyCFunction)model_bounds, METH_O, "(cumul[s + 1], cumul[s])"},
    {"find_bounds", (PyCFunction)model_find_bounds, METH_O, "The symbol s with cumul[s+1] <= cum < cumul[s], and those bounds"},
    {"find", (PyCFunction)model_find, METH_O, "The symbol holding cumulative count cum"},
    {"code", (PyCFunction)model_code, METH_O, "The encoder's step: bounds(symbol), then update(symbol)"},
    {"decode", (PyCFunction)model_decode, METH_O, "The decoder's step: find_bounds(cum), then update"},
    {"update", (PyCFunction)model_update_method, METH_O, "[VE] update after a coded symbol"},
    {"flush", (PyCFunction)model_flush, METH_NOARGS, "Nothing to do (models.FenwickModel's flush): the counts are always exact"},
    {"cumul_list", (PyCFunction)model_cumul_list, METH_NOARGS, "The spec's cumul table"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef model_getset[] = {
    {"n", (getter)model_get_n, NULL, "number of symbols", NULL},
    {"total", (getter)model_get_total, NULL, "cumul[0]", NULL},
    {"freq", (getter)model_get_freq, NULL, "the counts (a copy)", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject ModelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "mpeg4fa.codecs.fba._fbacore.Model",
    .tp_basicsize = sizeof(ModelObject),
    .tp_dealloc = (destructor)model_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The adaptive counts of one symbol (models.FenwickModel's counts, kept in C with block sums).",
    .tp_methods = model_methods,
    .tp_getset = model_getset,
    .tp_init = (initproc)model_init,
    .tp_new = PyType_GenericNew,
};

/* ---- the models of a segment ------------------------------------------------------------------------- */

/* One model of a segment: an adaptive Model, or a uniform I-plane model of `size` symbols. */
typedef struct {
    ModelObject *adaptive; /* a reference held for the call (release_models); NULL for a uniform model */
    int64_t size;
} SegmentModel;

static void release_models(SegmentModel *models, Py_ssize_t count) {
    if (models == NULL) return;
    for (Py_ssize_t i = 0; i < count; i++) Py_XDECREF(models[i].adaptive);
    PyMem_Free(models);
}

/* Read the models of a segment (ints or Models); returns the count, or -1 with an exception set.  Each Model
 * is referenced until release_models: an allocation during the call may run a finalizer that changes the
 * list the models came from. */
static Py_ssize_t segment_models(PyObject *fast, SegmentModel **out) {
    Py_ssize_t count = PySequence_Fast_GET_SIZE(fast);
    PyObject **items = PySequence_Fast_ITEMS(fast);
    SegmentModel *models = PyMem_New(SegmentModel, count > 0 ? count : 1);
    if (models == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < count; i++) {
        PyObject *item = items[i];
        if (PyLong_CheckExact(item)) {
            long long size = PyLong_AsLongLong(item);
            if (size == -1 && PyErr_Occurred()) PyErr_Clear();
            if (size < 1 || size > MAX_UNIFORM) {
                PyErr_Format(UsageError_cls, "a uniform model has 1..%d symbols, got %R", MAX_UNIFORM, item);
                release_models(models, i);
                return -1;
            }
            models[i].adaptive = NULL;
            models[i].size = size;
        } else if (Py_IS_TYPE(item, &ModelType) && ((ModelObject *)item)->freq == NULL) {
            PyErr_SetString(PyExc_TypeError, "a segment's Model was never initialised");
            release_models(models, i);
            return -1;
        } else if (Py_IS_TYPE(item, &ModelType)) {
            Py_INCREF(item);
            models[i].adaptive = (ModelObject *)item;
            models[i].size = ((ModelObject *)item)->n;
        } else {
            PyErr_Format(PyExc_TypeError, "a segment's model is an int or a _fbacore.Model, not %.100s",
                         Py_TYPE(item)->tp_name);
            release_models(models, i);
            return -1;
        }
    }
    *out = models;
    return count;
}

/* The models of a plane's three segments (viseme, expression, low-level), read by segment_models. */
typedef struct {
    PyObject *fast[3];
    SegmentModel *models[3];
    Py_ssize_t count[3];
} PlaneModels;

static int plane_models_open(PlaneModels *pm, PyObject *vis, PyObject *expr, PyObject *low) {
    PyObject *args[3] = {vis, expr, low};
    static const char *what[3] = {"viseme models", "expression models", "low-level models"};
    for (int i = 0; i < 3; i++) {
        if ((pm->fast[i] = PySequence_Fast(args[i], what[i])) == NULL) return -1;
        if ((pm->count[i] = segment_models(pm->fast[i], &pm->models[i])) < 0) {
            pm->count[i] = 0;
            return -1;
        }
    }
    return 0;
}

static void plane_models_close(PlaneModels *pm) {
    for (int i = 0; i < 3; i++) {
        release_models(pm->models[i], pm->count[i]);
        Py_XDECREF(pm->fast[i]);
    }
}

/* ---- decode_segment ----------------------------------------------------------------------------------- */

typedef struct {
    const unsigned char *data;
    Py_ssize_t nbytes; /* the buffer's length: no byte at or past it is read */
    Py_ssize_t nbits; /* bits of data that exist (<= 8 * nbytes); later bits read as 0 */
    Py_ssize_t p; /* the next bit to read */
    Py_ssize_t nread; /* data bits read, stuffed bits not counted */
    int zerorun;
    Py_ssize_t nstuffed; /* stuffed '1's dropped */
    Py_ssize_t last_stuffed; /* the data-bit index before which the last one was dropped */
    Py_ssize_t miss_index; /* the first stuffed '1' that was absent: its data-bit index (-1: none) ... */
    Py_ssize_t miss_bit; /* ... and its bit offset */
} BitSource;

static inline int bit_at(const BitSource *r, Py_ssize_t p) {
    return p < r->nbits ? (r->data[p >> 3] >> (7 - (p & 7))) & 1 : 0;
}

/* [VD] bit_out_psc_layer: one data bit, dropping the '1' stuffed after 22 zeros. */
static inline int read_data_bit(BitSource *r) {
    if (r->zerorun == ZERO_RUN_LIMIT) {
        if (bit_at(r, r->p)) {
            r->nstuffed++;
            r->last_stuffed = r->nread;
            r->p++;
        } else if (r->miss_index < 0) {
            r->miss_index = r->nread;
            r->miss_bit = r->p;
        }
        r->zerorun = 0;
    }
    int bit = bit_at(r, r->p);
    r->p++;
    r->nread++;
    r->zerorun = bit ? 0 : r->zerorun + 1;
    return bit;
}

/* Stuffed '1's dropped before data-bit index `limit` (bisect_left(stuffed, limit) in arith.py).  Stuffed
 * bits are at least 22 data bits apart, so at most the last one can lie in the look-ahead window. */
static inline Py_ssize_t stuffed_before(const BitSource *r, Py_ssize_t limit) {
    return r->nstuffed - (r->nstuffed && r->last_stuffed >= limit ? 1 : 0);
}

static PyObject *raise_at(PyObject *cls, PyObject *message, Py_ssize_t bit) {
    if (message == NULL) return NULL;
    PyObject *args = PyTuple_Pack(1, message);
    Py_DECREF(message);
    if (args == NULL) return NULL;
    PyObject *kwargs = Py_BuildValue("{s:n}", "bit", bit);
    if (kwargs == NULL) {
        Py_DECREF(args);
        return NULL;
    }
    PyObject *error = PyObject_Call(cls, args, kwargs);
    Py_DECREF(args);
    Py_DECREF(kwargs);
    if (error != NULL) {
        PyErr_SetObject((PyObject *)Py_TYPE(error), error);
        Py_DECREF(error);
    }
    return NULL;
}

/* low <= code <= high holds for any input (arith.py's invariants), so every count found lies in 0..total-1;
 * checked all the same, so that no broken invariant can index past a table. */
static Py_ssize_t broken_invariant(void) {
    PyErr_SetString(PyExc_SystemError, "_fbacore: the arithmetic decoder's registers left their invariant");
    return -1;
}

/* `count` (0..31) data bits.  When no run of 22 zeros can complete among them and they all lie within
 * nbits, they are taken at once (from a 64-bit load when 8 bytes are there); otherwise one at a time. */
static inline uint32_t read_data_bits(BitSource *r, int count) {
    if (r->zerorun + count <= ZERO_RUN_LIMIT && r->p + count <= r->nbits) {
        Py_ssize_t first = r->p >> 3;
        int skip = (int)(r->p & 7);
        uint64_t word = 0;
        if (first + 8 <= r->nbytes) { /* one unaligned load, big-endian */
            memcpy(&word, r->data + first, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
            word = __builtin_bswap64(word);
#elif !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_BIG_ENDIAN__
#error "_fbacore.c: unknown byte order"
#endif
        } else {
            for (int i = 0; i < 8; i++) word = (word << 8) | (first + i < r->nbytes ? r->data[first + i] : 0);
        }
        uint32_t bits = (uint32_t)(((word << skip) >> 1) >> (63 - count)); /* no shift by 64 for count 0 */
        r->p += count;
        r->nread += count;
        r->zerorun = bits ? __builtin_ctz(bits) : r->zerorun + count;
        return bits;
    }
    uint32_t bits = 0;
    for (int i = 0; i < count; i++) bits = (bits << 1) | (uint32_t)read_data_bit(r);
    return bits;
}

/* Decode one segment; fills symbols[count]; returns the end, or -1 with an exception set.
 *
 * The renormalisation of decode_a_symbol doubles the interval while it lies in one half (E1/E2) or
 * straddles the middle within the middle half (E3), reading one bit per doubling.  As in arith.py, the
 * doublings are done in two batches: the k1 leading bits that low and high share, then the k3 straddling
 * doublings (leading 1s of low and 0s of high below their top bits); E1/E2 cannot follow E3.  The code
 * register takes the same shifts and the k1 + k3 bits read. */
static Py_ssize_t decode_core(BitSource *r, Py_ssize_t pos, const SegmentModel *models, Py_ssize_t count,
                              int64_t *symbols, PyObject *offsets) {
    uint32_t low = 0, high = TOP, code = read_data_bits(r, 16); /* decoder_reset() */
    for (Py_ssize_t k = 0; k < count; k++) {
        if (offsets != NULL) {
            Py_ssize_t shifts = r->nread - 16;
            PyObject *v = PyLong_FromSsize_t(pos + shifts + stuffed_before(r, shifts + 1));
            if (v == NULL || PyList_Append(offsets, v) < 0) {
                Py_XDECREF(v);
                return -1;
            }
            Py_DECREF(v);
        }
        int64_t length = (int64_t)high - low + 1;
        int64_t total, c_low, c_high;
        Py_ssize_t symbol;
        ModelObject *m = models[k].adaptive;
        if (code < low || code > high) return broken_invariant();
        if (m == NULL) { /* uniform: cumul[s] = n - s */
            total = models[k].size;
            int64_t cum = cum_count((int64_t)code - low + 1, total, length);
            if (cum < 0 || cum >= total) return broken_invariant();
            symbol = (Py_ssize_t)(total - 1 - cum);
            c_high = total - symbol;
            c_low = c_high - 1;
        } else { /* decode_a_symbol's search: near the last symbol, else as a walk from it; then [VE] update */
            total = m->total;
            int32_t below = m->hit_below, above = below + m->freq[m->hit];
            uint64_t scaled = (uint64_t)total * (high - code);
            Py_ssize_t last = m->hit;
            if (m->repeats >= 2 && (uint64_t)below * length <= scaled && (uint64_t)above * length > scaled)
                symbol = last; /* the model repeats its symbol: a branch that holds costs nothing */
            else /* a branch on where the symbol lies would mostly be mispredicted */
                symbol = model_find_window(m, scaled, (uint64_t)length, &below, &above);
            if (symbol < 0) {
                int64_t cum = cum_count((int64_t)code - low + 1, total, length);
                if (cum < 0 || cum >= total) return broken_invariant();
                symbol = model_find_cached(m, (int32_t)(total - cum), &below);
                above = below + m->freq[symbol];
            }
            c_high = total - below;
            c_low = total - above;
            m->repeats = symbol == last ? (m->repeats < 2 ? m->repeats + 1 : 2) : 0;
            model_update(m, symbol);
        }
        narrow(low, length, c_low, c_high, total, &low, &high);
        /* Without branches (whether a doubling applies is the data's, which a branch would mispredict): a
         * shift by 0 leaves each register as it is. */
        int k1 = 16 - bit_length(low ^ high);
        low = (low << k1) & TOP;
        high = ((high << k1) & TOP) | ((1u << k1) - 1);
        int k3 = straddle_doublings(low, high); /* now low < Q2 <= high */
        low = (low & Q2) | ((low << k3) & 0x7FFF);
        high = (high & Q2) | ((high << k3) & 0x7FFF) | ((1u << k3) - 1);
        uint32_t bits = read_data_bits(r, k1 + k3); /* bits < 2**(k1 + k3) */
        code = ((code << k1) & TOP) | (bits >> k3);
        code = (code & Q2) | ((code << k3) & 0x7FFF) | (bits & ((1u << k3) - 1));
        symbols[k] = symbol;
    }
    /* The encoder wrote shifts + 2 data bits; the decoder read shifts + 16. */
    Py_ssize_t data_bits = r->nread - LOOKAHEAD_BITS;
    Py_ssize_t end = pos + data_bits + stuffed_before(r, data_bits);
    if (end > r->nbits) {
        raise_at(EndOfStream_cls,
                 PyUnicode_FromFormat("arithmetic-coded segment runs %zd bit(s) past the end of the stream",
                                      end - r->nbits),
                 r->nbits);
        return -1;
    }
    if (r->miss_index >= 0 && r->miss_index < data_bits) {
        raise_at(StuffingError_cls,
                 PyUnicode_FromString("expected a stuffed '1' after 22 zeros of arithmetic-coded data, found '0'"),
                 r->miss_bit);
        return -1;
    }
    return end;
}

static PyObject *fbacore_decode_segment(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer buffer;
    Py_ssize_t nbits, pos;
    PyObject *models_arg, *offsets = Py_None;
    if (!PyArg_ParseTuple(args, "y*nnO|O:decode_segment", &buffer, &nbits, &pos, &models_arg, &offsets)) return NULL;
    PyObject *result = NULL, *fast = NULL, *list = NULL;
    SegmentModel *models = NULL;
    int64_t *symbols = NULL;
    Py_ssize_t count = 0;
    /* A position past nbits reads zeros and ends in EndOfStream, as in arith.py. */
    if (nbits < 0 || nbits > buffer.len * 8 || pos < 0 || pos > PY_SSIZE_T_MAX / 4) {
        PyErr_Format(UsageError_cls, "bit position %zd / %zd bits outside the %zd-byte buffer", pos, nbits,
                     buffer.len);
        goto done;
    }
    if (offsets != Py_None && !PyList_Check(offsets)) {
        PyErr_SetString(PyExc_TypeError, "offsets must be a list or None");
        goto done;
    }
    fast = PySequence_Fast(models_arg, "models must be a sequence");
    if (fast == NULL) goto done;
    count = segment_models(fast, &models);
    if (count < 0) goto done;
    symbols = PyMem_New(int64_t, count > 0 ? count : 1);
    if (symbols == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    BitSource r = {buffer.buf, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
    Py_ssize_t end = decode_core(&r, pos, models, count, symbols, offsets == Py_None ? NULL : offsets);
    if (end < 0) goto done;
    list = PyList_New(count);
    if (list == NULL) goto done;
    for (Py_ssize_t k = 0; k < count; k++) {
        PyObject *v = PyLong_FromLongLong(symbols[k]);
        if (v == NULL) goto done;
        PyList_SET_ITEM(list, k, v);
    }
    result = Py_BuildValue("On", list, end);
done:
    Py_XDECREF(list);
    PyMem_Free(symbols);
    release_models(models, count);
    Py_XDECREF(fast);
    PyBuffer_Release(&buffer);
    return result;
}

/* ---- encode_segment ----------------------------------------------------------------------------------- */

typedef struct {
    unsigned char *buf;
    Py_ssize_t cap; /* bytes */
    Py_ssize_t nbits;
    int zerorun;
    Py_ssize_t pending; /* opposite bits waiting for the next settled bit */
} BitSink;

static inline uint64_t load_be64(const unsigned char *p) {
    uint64_t word;
    memcpy(&word, p, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    word = __builtin_bswap64(word);
#endif
    return word;
}

static inline void store_be64(unsigned char *p, uint64_t word) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    word = __builtin_bswap64(word);
#endif
    memcpy(p, &word, 8);
}

/* Room for `count` more bits and the 8 zero bytes past them, which let the bits be ORed in with one 64-bit
 * load and store. */
static inline int sink_room(BitSink *w, Py_ssize_t count) {
    Py_ssize_t need = ((w->nbits + count) >> 3) + 9;
    if (need > w->cap) {
        Py_ssize_t cap = w->cap;
        while (cap < need) cap *= 2;
        unsigned char *grown = PyMem_Realloc(w->buf, cap);
        if (grown == NULL) {
            PyErr_NoMemory();
            return -1;
        }
        memset(grown + w->cap, 0, cap - w->cap);
        w->buf = grown;
        w->cap = cap;
    }
    return 0;
}

/* `count` (0..56) bits (bits < 2**count), MSB first, as they are, where sink_room has made room for them: one
 * 64-bit load and store (the two shifts keep count 0 defined). */
static inline void or_bits(BitSink *w, uint64_t bits, int count) {
    unsigned char *at = w->buf + (w->nbits >> 3);
    store_be64(at, load_be64(at) | ((bits << (63 - (w->nbits & 7) - count)) << 1));
    w->nbits += count;
}

/* `count` (0..32) bits, MSB first, as they are (no stuffing). */
static inline int put_raw_bits(BitSink *w, uint32_t bits, int count) {
    if (sink_room(w, count) < 0) return -1;
    or_bits(w, bits, count);
    return 0;
}

static int put_raw(BitSink *w, int bit) { return put_raw_bits(w, (uint32_t)bit, 1); }

/* `count` bits of a field outside the coded data (no stuffing), MSB first */
static int put_field(BitSink *w, uint64_t value, int count) {
    for (int i = count - 1; i >= 0; i--)
        if (put_raw(w, (int)((value >> i) & 1)) < 0) return -1;
    return 0;
}

/* [VE] bit_in_psc_layer: never 23 zeros in a row inside coded data. */
static int put_bit(BitSink *w, int bit) {
    if (w->zerorun == ZERO_RUN_LIMIT) {
        if (put_raw(w, 1) < 0) return -1;
        w->zerorun = 0;
    }
    if (put_raw(w, bit) < 0) return -1;
    w->zerorun = bit ? 0 : w->zerorun + 1;
    return 0;
}

/* `count` (0..32) coded bits, MSB first, through bit_in_psc_layer: at once when no run of 22 zeros can
 * complete before the last of them (a '1' stuffed after 22 zeros goes before the next bit), else one by one. */
static inline int put_bits(BitSink *w, uint32_t bits, int count) {
    if (w->zerorun + count <= ZERO_RUN_LIMIT) {
        if (put_raw_bits(w, bits, count) < 0) return -1;
        w->zerorun = bits ? __builtin_ctz(bits) : w->zerorun + count;
        return 0;
    }
    for (int i = count - 1; i >= 0; i--)
        if (put_bit(w, (int)((bits >> i) & 1)) < 0) return -1;
    return 0;
}

/* [VE] bit_opp_bits: a settled bit, then the pending bits, all its opposite. */
static inline int put_settled(BitSink *w, int bit) {
    if (put_bits(w, (uint32_t)bit, 1) < 0) return -1;
    for (; w->pending > 0;) {
        int count = w->pending < 32 ? (int)w->pending : 32;
        if (put_bits(w, bit ? 0 : (uint32_t)(((uint64_t)1 << count) - 1), count) < 0) return -1;
        w->pending -= count;
    }
    return 0;
}

/* The bits as arith.encode_segment returns them: one int, MSB first. */
static PyObject *sink_value(const BitSink *w) {
    if (w->nbits <= 64) {
        unsigned long long value = w->nbits ? load_be64(w->buf) >> (64 - w->nbits) : 0;
        return PyLong_FromUnsignedLongLong(value);
    }
    /* right-aligned big-endian bytes, then one int */
    Py_ssize_t nbytes = (w->nbits + 7) >> 3;
    int pad = (int)(nbytes * 8 - w->nbits);
    unsigned char *aligned = PyMem_Malloc(nbytes);
    if (aligned == NULL) return PyErr_NoMemory();
    for (Py_ssize_t i = 0; i < nbytes; i++)
        aligned[i] = (unsigned char)(pad ? ((i ? w->buf[i - 1] << (8 - pad) : 0) | (w->buf[i] >> pad)) : w->buf[i]);
#if PY_VERSION_HEX >= 0x030D0000
    PyObject *value = PyLong_FromUnsignedNativeBytes(aligned, (size_t)nbytes, Py_ASNATIVEBYTES_BIG_ENDIAN);
#else
    PyObject *value = _PyLong_FromByteArray(aligned, (size_t)nbytes, 0, 0);
#endif
    PyMem_Free(aligned);
    return value;
}

/* [VE] AR_Encode of symbols[0..count) (each already checked to lie in its model: encode_symbols_ok), then
 * encoder_flush(); *slack receives arith.flush_slack of the flush.  The sink's zero run and pending bits
 * start afresh: each segment is coded on its own. */
static int encode_core(BitSink *w, const SegmentModel *models, Py_ssize_t count, const int64_t *symbols,
                       int64_t *slack) {
    int64_t low = 0, high = TOP;
    w->zerorun = 0;
    w->pending = 0;
    for (Py_ssize_t k = 0; k < count; k++) {
        int64_t s = symbols[k];
        int64_t length = high - low + 1;
        int64_t total, c_low, c_high;
        ModelObject *m = models[k].adaptive;
        if (m == NULL) {
            total = models[k].size;
            c_high = total - s;
            c_low = c_high - 1;
        } else {
            total = m->total;
            c_high = total - model_below(m, (Py_ssize_t)s);
            c_low = c_high - m->freq[s];
            model_update(m, (Py_ssize_t)s);
        }
        uint32_t lo, hi;
        narrow(low, length, c_low, c_high, total, &lo, &hi);
        if (hi + 1 == lo) { /* hi = lo - 1 (mod 2**32): an empty interval (arith._EMPTY_INTERVAL), which only a
                             * MAX_FREQUENCY-symbol model past its halving gives (its total outgrows length) */
            PyErr_Format(UsageError_cls,
                         "a symbol's interval is empty: its model's total (%lld) exceeds the coder's length (%lld)",
                         (long long)total, (long long)length);
            return -1;
        }
        /* The renormalisation in two batches, as decode_core's: the k1 leading bits low and high share are
         * settled (E1/E2: the first with the pending bits after it), then k3 straddling doublings (E3) add
         * to the pending bits; E1/E2 cannot follow E3.  The settled bits go out with the pending ones in one
         * write where no '1' can need to be stuffed among them. */
        int k1 = 16 - bit_length(lo ^ hi);
        if (k1) {
            uint32_t settled = lo >> (16 - k1), first = settled >> (k1 - 1), others = settled & ((1u << (k1 - 1)) - 1);
            Py_ssize_t count = k1 + w->pending; /* the first settled bit, the pending ones, the other k1 - 1 */
            if (count <= ZERO_RUN_LIMIT - w->zerorun) {
                if (sink_room(w, ZERO_RUN_LIMIT) < 0) return -1;
                uint32_t opposite = ((1u << w->pending) - 1) & (first - 1); /* 1s after a 0, 0s after a 1 */
                uint32_t bits = (first << (count - 1)) | (opposite << (k1 - 1)) | others;
                or_bits(w, bits, (int)count);
                w->zerorun = bits ? __builtin_ctz(bits) : w->zerorun + (int)count;
                w->pending = 0;
            } else {
                if (put_settled(w, (int)first) < 0) return -1;
                if (put_bits(w, others, k1 - 1) < 0) return -1;
            }
        }
        lo = (lo << k1) & TOP;
        hi = ((hi << k1) & TOP) | ((1u << k1) - 1);
        int k3 = straddle_doublings(lo, hi);
        w->pending += k3;
        low = (lo & Q2) | ((lo << k3) & 0x7FFF);
        high = (hi & Q2) | ((hi << k3) & 0x7FFF) | ((1u << k3) - 1);
    }
    /* encoder_flush(): one more pending bit, then the bit that selects the quarter holding the interval. */
    *slack = low >= Q1 ? high - Q3 : -1; /* arith.flush_slack */
    w->pending++;
    return put_settled(w, low < Q1 ? 0 : 1);
}

static int sink_open(BitSink *w) {
    w->cap = 128;
    w->nbits = 0;
    w->zerorun = 0;
    w->pending = 0;
    w->buf = PyMem_Calloc(w->cap, 1);
    if (w->buf == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

static PyObject *fbacore_encode_segment(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *models_arg, *symbols_arg, *slack = Py_None, *offsets_arg = Py_None;
    if (!PyArg_ParseTuple(args, "OO|OO:encode_segment", &models_arg, &symbols_arg, &slack, &offsets_arg))
        return NULL;
    PyObject *result = NULL, *fast_models = NULL, *fast_symbols = NULL, *fast_offsets = NULL;
    SegmentModel *models = NULL;
    int64_t *symbols = NULL;
    Py_ssize_t count = 0, nmodels = 0;
    BitSink w = {NULL, 0, 0, 0, 0};
    if (slack != Py_None && !PyList_Check(slack)) {
        PyErr_SetString(PyExc_TypeError, "slack must be a list or None");
        return NULL;
    }
    fast_models = PySequence_Fast(models_arg, "models must be a sequence");
    if (fast_models == NULL) goto done;
    fast_symbols = PySequence_Fast(symbols_arg, "symbols must be a sequence");
    if (fast_symbols == NULL) goto done;
    count = PySequence_Fast_GET_SIZE(fast_models);
    if (count != PySequence_Fast_GET_SIZE(fast_symbols)) {
        PyErr_Format(UsageError_cls, "%zd models for %zd symbols", count, PySequence_Fast_GET_SIZE(fast_symbols));
        goto done;
    }
    if (offsets_arg != Py_None) { /* symbol k is symbols[k] - offsets[k] (the encoder's levels minus minima) */
        fast_offsets = PySequence_Fast(offsets_arg, "offsets must be a sequence");
        if (fast_offsets == NULL) goto done;
        if (PySequence_Fast_GET_SIZE(fast_offsets) != count) {
            PyErr_Format(UsageError_cls, "%zd offsets for %zd symbols", PySequence_Fast_GET_SIZE(fast_offsets), count);
            goto done;
        }
    }
    if ((nmodels = segment_models(fast_models, &models)) < 0) goto done;
    symbols = PyMem_New(int64_t, count > 0 ? count : 1);
    if (symbols == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    /* The symbols are read and checked first; a bad one (its error set) is raised after the symbols before it
     * are coded, so that the models have counted them, as arith.encode_segment's have (it codes as it checks). */
    Py_ssize_t k = 0;
    for (; k < count; k++) {
        /* A symbol's __index__ may run Python code: the list is read afresh for each symbol. */
        if (k >= PySequence_Fast_GET_SIZE(fast_symbols)) {
            PyErr_SetString(PyExc_RuntimeError, "the symbols changed during encode_segment");
            break;
        }
        PyObject *item = PySequence_Fast_GET_ITEM(fast_symbols, k);
        Py_INCREF(item);
        int overflow;
        long long s = PyLong_AsLongLongAndOverflow(item, &overflow);
        if (s == -1 && PyErr_Occurred()) {
            Py_DECREF(item);
            break;
        }
        if (fast_offsets != NULL && !overflow) {
            if (k >= PySequence_Fast_GET_SIZE(fast_offsets)) {
                PyErr_SetString(PyExc_RuntimeError, "the offsets changed during encode_segment");
                Py_DECREF(item);
                break;
            }
            long long o = PyLong_AsLongLongAndOverflow(PySequence_Fast_GET_ITEM(fast_offsets, k), &overflow);
            if (o == -1 && PyErr_Occurred()) {
                Py_DECREF(item);
                break;
            }
            /* both operands are well inside int64 for any coded level; beyond 2^62 the subtraction is refused */
            if (!overflow && (s > (1LL << 62) || s < -(1LL << 62) || o > (1LL << 62) || o < -(1LL << 62)))
                overflow = 1;
            if (!overflow) {
                s -= o;
                if (s < 0 || s >= models[k].size) {
                    PyErr_Format(UsageError_cls, "symbol %lld outside its model's 0..%lld", s,
                                 (long long)models[k].size - 1);
                    Py_DECREF(item);
                    break;
                }
            }
        }
        if (overflow || s < 0 || s >= models[k].size) {
            PyErr_Format(UsageError_cls, "symbol %S outside its model's 0..%lld", item, (long long)models[k].size - 1);
            Py_DECREF(item);
            break;
        }
        Py_DECREF(item);
        symbols[k] = s;
    }
    if (k < count) { /* symbol k is bad */
        PyObject *type, *value, *traceback;
        PyErr_Fetch(&type, &value, &traceback);
        int64_t ignored;
        if (sink_open(&w) == 0 && encode_core(&w, models, k, symbols, &ignored) == 0) {
            PyErr_Restore(type, value, traceback);
        } else {
            Py_XDECREF(type);
            Py_XDECREF(value);
            Py_XDECREF(traceback);
        }
        goto done;
    }
    if (sink_open(&w) < 0) goto done;
    int64_t flush_slack;
    if (encode_core(&w, models, count, symbols, &flush_slack) < 0) goto done;
    if (slack != Py_None) {
        PyObject *v = PyLong_FromLongLong(flush_slack);
        if (v == NULL || PyList_Append(slack, v) < 0) {
            Py_XDECREF(v);
            goto done;
        }
        Py_DECREF(v);
    }
    PyObject *value = sink_value(&w);
    if (value == NULL) goto done;
    result = Py_BuildValue("Nn", value, w.nbits);
done:
    PyMem_Free(w.buf);
    PyMem_Free(symbols);
    release_models(models, nmodels);
    Py_XDECREF(fast_offsets);
    Py_XDECREF(fast_symbols);
    Py_XDECREF(fast_models);
    return result;
}

/* ---- decode_p_run: a run of P planes (fast_planes.FastPPlanes._compiled_p_run) ---------------------------
 *
 * The same steps as fast_planes.FastPPlanes._fast_p_plane for each plane of a run of P planes, and between
 * planes the checks of stream_decoder.StreamDecoder._planes: as long as every plane is an ordinary P plane
 * (14496-2 s6.2.10 fba_object_plane_header with is_intra 0 and fba_object_mask 01; decode_pfap: the viseme
 * and expression segments and their 1-bit fields, then the low-level segment) whose levels reconstruct
 * within their checks.  It stops, before reading anything of it, at a plane that is anything else (an I
 * plane, a start code other than fba_object_plane_start_code, the last 64 bits of the stream, a skip count
 * past the frame budget): Python decodes that one.  A plane whose segments fail, or whose reconstruction
 * or frame budget needs the Python path's checks, ends the run too; it is handed back with what was read
 * (PENDING_ERROR, PENDING_FINISH), so that Python raises the same error at the same bit, or finishes it.
 */

#define NUM_FIELDS 76
#define PLANE_START_CODE 0x000001BBu
#define RUN_PENDING_ERROR 1
#define RUN_PENDING_FINISH 2
#define RECON_LIMIT ((int64_t)1 << 62) /* values C takes; each plane adds far less than 2**62 */
#define INT32_MIN_VALUE (-((int64_t)1 << 31))
#define INT32_MAX_VALUE (((int64_t)1 << 31) - 1)

/* Where an error happens, as fast_planes._fast_error's (structure, element); 0 is the low-level segment. */
enum { AT_FAP_SEGMENT, AT_VISEME_SEGMENT, AT_VISEME_DEF, AT_EXPRESSION_SEGMENT, AT_INIT_FACE, AT_EXPRESSION_DEF };

/* `count` (0..57) bits at pos, MSB first; the caller has checked that pos + count <= nbits, and the buffer
 * holds at least (nbits + 7) / 8 bytes.  One 64-bit load where 8 bytes are there (a plane's start-code
 * check reads 32 bits: bit by bit it was 2 % of a typical VTTS decode). */
static uint64_t peek_bits(const unsigned char *data, Py_ssize_t nbits, Py_ssize_t pos, int count) {
    if (count == 0) return 0;
    Py_ssize_t first = pos >> 3, nbytes = (nbits + 7) >> 3;
    uint64_t word = 0;
    if (first + 8 <= nbytes) word = load_be64(data + first);
    else
        for (int i = 0; i < 8; i++) word = (word << 8) | (first + i < nbytes ? data[first + i] : 0);
    return (word << (pos & 7)) >> (64 - count);
}

typedef struct {
    int64_t *items;
    Py_ssize_t len, cap;
} Int64s;

/* Room for `extra` more values (the growth is amortised: doubling). */
static int reserve_int64(Int64s *v, Py_ssize_t extra) {
    if (v->len + extra <= v->cap) return 0;
    Py_ssize_t cap = v->cap ? v->cap : 1024;
    while (cap < v->len + extra) cap *= 2;
    int64_t *grown = PyMem_Realloc(v->items, (size_t)cap * sizeof(int64_t));
    if (grown == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    v->items = grown;
    v->cap = cap;
    return 0;
}

/* `count` values at once (one check for a plane's record or state). */
static inline int push_int64s(Int64s *v, const int64_t *x, Py_ssize_t count) {
    if (reserve_int64(v, count) < 0) return -1;
    if (count) memcpy(v->items + v->len, x, (size_t)count * sizeof(int64_t)); /* items is NULL until then */
    v->len += count;
    return 0;
}

/* Value `index` of native int64s at `data`, loaded with memcpy: a buffer or bytes object may lie at any
 * address. */
static inline int64_t load_int64(const void *data, Py_ssize_t index) {
    int64_t value;
    memcpy(&value, (const char *)data + 8 * index, 8);
    return value;
}

/* Value `index` of int64 bytes. */
static inline int64_t int64_at(PyObject *bytes, Py_ssize_t index) { return load_int64(PyBytes_AS_STRING(bytes), index); }

/* The values as bytes, native int64s (what array('q') reads). */
static PyObject *int64_bytes(const Int64s *v) {
    return PyBytes_FromStringAndSize(v->len ? (const char *)v->items : "", v->len * (Py_ssize_t)sizeof(int64_t));
}

static int load_int64s(PyObject *seq, int64_t *out, Py_ssize_t count, const char *what) {
    PyObject *fast = PySequence_Fast(seq, what);
    if (fast == NULL) return -1;
    if (PySequence_Fast_GET_SIZE(fast) != count) {
        PyErr_Format(PyExc_ValueError, "%s: %zd values expected", what, count);
        Py_DECREF(fast);
        return -1;
    }
    for (Py_ssize_t i = 0; i < count; i++) {
        PyObject *item = PySequence_Fast_GET_ITEM(fast, i);
        if (!PyLong_CheckExact(item)) { /* no __index__: no Python code runs while the list is read */
            PyErr_Format(PyExc_TypeError, "%s: ints expected", what);
            Py_DECREF(fast);
            return -1;
        }
        out[i] = PyLong_AsLongLong(item);
        if (out[i] == -1 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

static PyObject *int64_list(const int64_t *items, Py_ssize_t count) {
    PyObject *list = PyList_New(count);
    if (list == NULL) return NULL;
    for (Py_ssize_t i = 0; i < count; i++) {
        PyObject *v = PyLong_FromLongLong(items[i]);
        if (v == NULL) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, i, v);
    }
    return list;
}

/* A run's planes as planes.PlaneRecords keeps them, RECORD_FIELDS int64s a plane (plane number, frame, bit,
 * end, is_intra, fap_quant, skip, has_start_code: a PlaneInfo without its time code, which a P plane has
 * not), and the Rows' frames and counts.  `planes` holds (frame, start, end, skip, start code seen) per
 * plane.  Records as tuples, one a plane, cost as much as decoding the plane's symbols. */
#define RECORD_FIELDS 8
static int run_records(const Int64s *planes, Py_ssize_t first_index, Py_ssize_t fap_quant, PyObject **records_out,
                       PyObject **frames_out, PyObject **counts_out) {
    Py_ssize_t count = planes->len / 5;
    PyObject *records = PyBytes_FromStringAndSize(NULL, count * RECORD_FIELDS * (Py_ssize_t)sizeof(int64_t));
    PyObject *frames = PyList_New(count), *counts = PyList_New(count);
    if (records == NULL || frames == NULL || counts == NULL) goto fail;
    char *at = PyBytes_AS_STRING(records);
    for (Py_ssize_t i = 0; i < count; i++) {
        const int64_t *p = planes->items + 5 * i;
        PyObject *frame = PyLong_FromLongLong(p[0]);
        if (frame == NULL) goto fail;
        PyList_SET_ITEM(frames, i, frame);
        PyObject *frames_covered = PyLong_FromLongLong(p[3] + 1);
        if (frames_covered == NULL) goto fail;
        PyList_SET_ITEM(counts, i, frames_covered);
        int64_t record[RECORD_FIELDS] = {first_index + i, p[0], p[1], p[2], 0, fap_quant, p[3], p[4]};
        memcpy(at + i * (Py_ssize_t)sizeof record, record, sizeof record);
    }
    *records_out = records;
    *frames_out = frames;
    *counts_out = counts;
    return 0;
fail:
    Py_XDECREF(records);
    Py_XDECREF(frames);
    Py_XDECREF(counts);
    return -1;
}

/* A bytearray resized to `size`, its room doubled when it runs out.  bytearray grows by an eighth at a time,
 * and a realloc that cannot grow in place copies the whole buffer: a long stream's states (4.5 MB for 7,500
 * planes) were copied about eight times over once glibc's mmap threshold had risen, as it does in any process
 * that has freed a large block (callgrind: 8 % of a 66-FAP decode).  A resize to twice the size, then down to
 * `size`, keeps the room (bytearray shrinks its allocation only below half of it). */
static int rows_grow(PyObject *rows, Py_ssize_t size) { /* size <= PY_SSIZE_T_MAX / 2 (the caller's check) */
    if (size >= ((PyByteArrayObject *)rows)->ob_alloc && PyByteArray_Resize(rows, 2 * size) < 0) return -1;
    return PyByteArray_Resize(rows, size);
}

static PyObject *fbacore_decode_p_run(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer buffer;
    Py_ssize_t nbits, pos, next_frame, max_frames, first_index, fap_quant;
    int start_code_seen;
    PyObject *vis_arg, *expr_arg, *low_arg, *high_table_arg, *low_table_arg, *recon_arg, *rows_arg;
    if (!PyArg_ParseTuple(args, "y*nnpOOOOOOO!nnnn:decode_p_run", &buffer, &nbits, &pos, &start_code_seen, &vis_arg,
                          &expr_arg, &low_arg, &high_table_arg, &low_table_arg, &recon_arg, &PyByteArray_Type,
                          &rows_arg, &next_frame, &max_frames, &first_index, &fap_quant))
        return NULL;
    PyObject *result = NULL, *pending = Py_None;
    PlaneModels pm = {{NULL, NULL, NULL}, {NULL, NULL, NULL}, {0, 0, 0}};
    SegmentModel *vis = NULL, *expr = NULL, *low = NULL;
    Py_ssize_t nvis = 0, nexpr = 0, nlow = 0;
    int64_t *high_table = NULL, *low_table = NULL, recon[NUM_FIELDS];
    int64_t *symbols = NULL;
    Int64s planes = {NULL, 0, 0};
    Py_ssize_t rows_had = PyByteArray_GET_SIZE(rows_arg); /* the Rows' states before the run (restored on error) */
    Py_INCREF(pending);
    if (nbits < 0 || nbits > buffer.len * 8 || pos < 0 || pos > nbits || !PyList_Check(recon_arg) ||
        PyList_GET_SIZE(recon_arg) != NUM_FIELDS || first_index < 0 || fap_quant < 0) {
        PyErr_SetString(UsageError_cls, "decode_p_run: bad position or state");
        goto done;
    }
    if (plane_models_open(&pm, vis_arg, expr_arg, low_arg) < 0) goto done;
    vis = pm.models[0], expr = pm.models[1], low = pm.models[2];
    nvis = pm.count[0], nexpr = pm.count[1], nlow = pm.count[2];
    Py_ssize_t nhigh = nvis + nexpr;
    /* high: (column, multiplier, base, has bounds, min, max) per symbol; low: (column, multiplier, base) */
    high_table = PyMem_New(int64_t, 6 * nhigh + 1);
    low_table = PyMem_New(int64_t, 3 * nlow + 1);
    symbols = PyMem_New(int64_t, nhigh + nlow + 1);
    if (high_table == NULL || low_table == NULL || symbols == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    if (load_int64s(high_table_arg, high_table, 6 * nhigh, "high-level table") < 0 ||
        load_int64s(low_table_arg, low_table, 3 * nlow, "low-level table") < 0)
        goto done;
    for (Py_ssize_t i = 0; i < nhigh; i++)
        if (high_table[6 * i] < 0 || high_table[6 * i] >= NUM_FIELDS || high_table[6 * i + 1] < 0 ||
            high_table[6 * i + 1] > (1 << 20) || high_table[6 * i + 2] < -(1 << 30) || high_table[6 * i + 2] > (1 << 30)) {
            PyErr_SetString(UsageError_cls, "decode_p_run: bad high-level table");
            goto done;
        }
    for (Py_ssize_t i = 0; i < nlow; i++)
        if (low_table[3 * i] < 0 || low_table[3 * i] >= NUM_FIELDS || low_table[3 * i + 1] < 0 ||
            low_table[3 * i + 1] > (1 << 20) || low_table[3 * i + 2] < -(1 << 30) || low_table[3 * i + 2] > (1 << 30)) {
            PyErr_SetString(UsageError_cls, "decode_p_run: bad low-level table");
            goto done;
        }
    for (Py_ssize_t i = 0; i < NUM_FIELDS; i++) {
        int overflow;
        PyObject *item = PyList_GET_ITEM(recon_arg, i);
        if (!PyLong_CheckExact(item)) goto finished; /* Python's path takes it */
        long long v = PyLong_AsLongLongAndOverflow(item, &overflow);
        if (v == -1 && PyErr_Occurred()) goto done;
        if (overflow || v >= RECON_LIMIT || v <= -RECON_LIMIT) goto finished; /* Python's path takes it */
        recon[i] = v;
    }
    const unsigned char *data = buffer.buf;
    /* Symbols (after the first plane's 3 + 4 + 66) times their largest step fit easily: |s| < 2**14,
     * |multiplier| <= 2**20, |base| <= 2**30, |recon| < 2**62 at the start, and a run is at most
     * max_frames <= 2**21 planes, each adding less than 2**35 per value.  So no sum leaves int64_t. */
    if (max_frames < 0 || max_frames > ((Py_ssize_t)1 << 24)) goto finished;
    for (Py_ssize_t plane = 0;; plane++) {
        Py_ssize_t start = pos;
        int seen = start_code_seen;
        if (plane > 0) { /* _planes: nextbits_bytealigned() and the end-of-stream cases */
            int stuffing = 8 - (int)(pos & 7);
            if (nbits - pos < 64) goto finished;
            uint64_t code = peek_bits(data, nbits, pos + stuffing, 32);
            seen = 0;
            if ((code >> 8) == 1) {
                if (code != PLANE_START_CODE) goto finished;
                seen = 1;
            }
        }
        /* fba_object_plane_header() of a P plane, as _fast_p_plane parses it */
        if (seen) {
            int count = 8 - (int)(pos & 7);
            if (pos + count + 36 > nbits || peek_bits(data, nbits, pos, count) != (((uint64_t)1 << (count - 1)) - 1))
                goto finished;
            pos += count + 32;
        } else if (pos + 4 > nbits) {
            goto finished;
        }
        uint64_t head = peek_bits(data, nbits, pos, 4); /* is_intra, fba_object_mask, skip_frames */
        if ((head & 14) != 2) goto rewind;
        pos += 4;
        Py_ssize_t skip = 0;
        if (head & 1) {
            for (;;) {
                if (pos + 4 > nbits) goto rewind;
                uint64_t chunk = peek_bits(data, nbits, pos, 4);
                pos += 4;
                skip += (Py_ssize_t)chunk;
                if (chunk != 15) break;
                if (skip > max_frames - next_frame - 1) goto rewind; /* the reference path raises its error */
            }
        }
        /* decode_pfap(): the segments and their fields.  From here on the models change: a failure is
         * handed back to Python as it is. */
        int where = AT_FAP_SEGMENT;
        Py_ssize_t at = pos, end;
        int64_t defs[3] = {0, 0, 0};
        if (nvis) {
            where = AT_VISEME_SEGMENT;
            BitSource r = {data, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
            if ((end = decode_core(&r, pos, vis, nvis, symbols, NULL)) < 0) goto segment_error;
            pos = end;
            where = AT_VISEME_DEF;
            at = pos;
            if (pos >= nbits) goto end_of_plane;
            defs[0] = (int64_t)peek_bits(data, nbits, pos, 1);
            pos += 1;
        }
        if (nexpr) {
            where = AT_EXPRESSION_SEGMENT;
            at = pos;
            BitSource r = {data, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
            if ((end = decode_core(&r, pos, expr, nexpr, symbols + nvis, NULL)) < 0) goto segment_error;
            pos = end;
            where = AT_INIT_FACE;
            at = pos;
            if (pos + 2 > nbits) {
                if (pos < nbits) {
                    at = pos + 1;
                    where = AT_EXPRESSION_DEF;
                }
                goto end_of_plane;
            }
            uint64_t pair = peek_bits(data, nbits, pos, 2);
            defs[1] = (int64_t)(pair >> 1);
            defs[2] = (int64_t)(pair & 1);
            pos += 2;
        }
        where = AT_FAP_SEGMENT;
        at = pos;
        {
            BitSource r = {data, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
            if ((end = decode_core(&r, pos, low, nlow, symbols + nhigh, NULL)) < 0) goto segment_error;
            pos = end;
        }
        /* apply_levels for a P plane (layout.apply_p_levels): value = recon + s * multiplier + base */
        int64_t high_values[7], low_values[NUM_FIELDS];
        int ok = nhigh <= 7 && nlow <= NUM_FIELDS;
        for (Py_ssize_t i = 0; ok && i < nhigh; i++) {
            const int64_t *h = high_table + 6 * i;
            high_values[i] = recon[h[0]] + (int64_t)symbols[i] * h[1] + h[2];
            if (h[3] && (high_values[i] < h[4] || high_values[i] > h[5])) ok = 0;
        }
        for (Py_ssize_t i = 0; ok && i < nlow; i++) {
            const int64_t *l = low_table + 3 * i;
            low_values[i] = recon[l[0]] + (int64_t)symbols[nhigh + i] * l[1] + l[2];
            if (low_values[i] < INT32_MIN_VALUE || low_values[i] > INT32_MAX_VALUE) ok = 0;
        }
        if (!ok || next_frame + skip + 1 > max_frames) { /* Python finishes it: its checks, its errors */
            PyObject *v = int64_list(symbols, nvis), *e = int64_list(symbols + nvis, nexpr),
                     *g = int64_list(symbols + nhigh, nlow);
            if (v != NULL && e != NULL && g != NULL) {
                Py_SETREF(pending, Py_BuildValue("(innnOOO(LLL)i)", RUN_PENDING_FINISH, start, pos, skip, v, e, g,
                                                 (long long)defs[0], (long long)defs[1], (long long)defs[2], seen));
            }
            Py_XDECREF(v);
            Py_XDECREF(e);
            Py_XDECREF(g);
            if (pending == NULL) goto done;
            pos = start;
            goto finished;
        }
        for (Py_ssize_t i = 0; i < nhigh; i++) recon[high_table[6 * i]] = high_values[i];
        if (nvis) recon[3] = defs[0];
        if (nexpr) {
            recon[8] = defs[1];
            recon[9] = defs[2];
        }
        for (Py_ssize_t i = 0; i < nlow; i++) recon[low_table[3 * i]] = low_values[i];
        int64_t record[5] = {next_frame, start, pos, skip, seen};
        /* the state after the plane, onto the Rows' bytearray */
        Py_ssize_t rows_size = PyByteArray_GET_SIZE(rows_arg);
        if (push_int64s(&planes, record, 5) < 0 || rows_size > PY_SSIZE_T_MAX / 2 - (Py_ssize_t)sizeof recon ||
            rows_grow(rows_arg, rows_size + (Py_ssize_t)sizeof recon) < 0)
            goto done;
        memcpy(PyByteArray_AS_STRING(rows_arg) + rows_size, recon, sizeof recon);
        next_frame += skip + 1;
        continue;
    rewind: /* not a plane this run decodes: Python reads it from its start */
        pos = start;
        goto finished;
    segment_error: {
        PyObject *type, *value, *traceback;
        PyErr_Fetch(&type, &value, &traceback);
        PyErr_NormalizeException(&type, &value, &traceback);
        Py_XDECREF(type);
        Py_XDECREF(traceback);
        if (value == NULL) goto done;
        Py_SETREF(pending, Py_BuildValue("(inNini)", RUN_PENDING_ERROR, start, value, where, at, seen));
        if (pending == NULL) goto done;
        pos = start;
        goto finished;
    }
    end_of_plane:
        Py_SETREF(pending, Py_BuildValue("(inOini)", RUN_PENDING_ERROR, start, Py_None, where, at, seen));
        if (pending == NULL) goto done;
        pos = start;
        goto finished;
    }
finished:
    for (Py_ssize_t i = 0; i < NUM_FIELDS && planes.len; i++) { /* the state after the last plane decoded */
        PyObject *v = PyLong_FromLongLong(recon[i]);
        if (v == NULL || PyList_SetItem(recon_arg, i, v) < 0) goto done; /* a finalizer may have shrunk it */
    }
    {
        PyObject *records, *frames, *counts;
        if (run_records(&planes, first_index, fap_quant, &records, &frames, &counts) < 0) goto done;
        result = Py_BuildValue("nNNNOn", pos, records, frames, counts, pending, next_frame);
    }
done:
    /* an error: the Rows as they were (the run's records never reach Python) */
    if (result == NULL && PyByteArray_Check(rows_arg) && PyByteArray_GET_SIZE(rows_arg) > rows_had) {
        PyObject *type, *value, *traceback;
        PyErr_Fetch(&type, &value, &traceback);
        if (PyByteArray_Resize(rows_arg, rows_had) < 0) PyErr_Clear(); /* shrinking: cannot fail */
        PyErr_Restore(type, value, traceback);
    }
    Py_XDECREF(pending);
    PyMem_Free(planes.items);
    PyMem_Free(symbols);
    PyMem_Free(high_table);
    PyMem_Free(low_table);
    plane_models_close(&pm);
    PyBuffer_Release(&buffer);
    return result;
}

/* ---- i_plane_head: an I plane up to its segments (stream_decoder.StreamDecoder._fast_i_plane) -------------
 * 14496-2 s6.2.10 fba_object_plane_header and fba_object_plane_data up to decode_new_minmax, read as
 * syntax.py reads them, for the common plane only: anything the reference path must read, because it raises
 * there or is rare, gives None and nothing is read (a missing bit, bad stuffing, is_intra 0, a BAP or reserved
 * fba_object_mask, a frame rate of 0 fps, a reserved time code, a marker bit 0, a skip count past the frames
 * the stream may still code, DCT coding). */
#define NUM_GROUPS 10
#define NUM_FAPS 68
/* constants.GROUP_BOUNDS (the 0-based index where each FAP group starts, then 68), given by _configure */
static int GROUP_BOUNDS[NUM_GROUPS + 1];

typedef struct {
    const unsigned char *data;
    Py_ssize_t nbits, pos;
    int short_; /* a read past nbits was refused */
} HeadReader;

static inline int head_u(HeadReader *h, int count) {
    if (h->short_ || h->pos + count > h->nbits) {
        h->short_ = 1;
        return 0;
    }
    int value = (int)peek_bits(h->data, h->nbits, h->pos, count);
    h->pos += count;
    return value;
}

/* decode_new_minmax's marker bits: before the first FAP of groups 2..10 and every 4th FAP after it. */
static int marker_before(int index) {
    for (int g = 1; g < NUM_GROUPS; g++)
        if (index >= GROUP_BOUNDS[g] && index < GROUP_BOUNDS[g + 1]) return (index - GROUP_BOUNDS[g]) % 4 == 0;
    return 0;
}

static PyObject *fbacore_i_plane_head(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer buffer;
    Py_ssize_t nbits, pos, skip_limit;
    int start_code_seen;
    if (!PyArg_ParseTuple(args, "y*nnpn:i_plane_head", &buffer, &nbits, &pos, &start_code_seen, &skip_limit))
        return NULL;
    PyObject *result = NULL;
    if (nbits < 0 || nbits > buffer.len * 8 || pos < 0 || pos > nbits || GROUP_BOUNDS[NUM_GROUPS] != NUM_FAPS) {
        PyErr_SetString(UsageError_cls, "i_plane_head: bad position, or the groups not configured");
        goto done;
    }
    HeadReader h = {(const unsigned char *)buffer.buf, nbits, pos, 0};
    if (start_code_seen) { /* next_start_code(): '0' then '1's to the byte boundary; the caller saw the code */
        int count = 8 - (int)(h.pos & 7);
        if (head_u(&h, count) != (1 << (count - 1)) - 1) goto refuse;
        h.pos += 32;
        if (h.pos > nbits) goto refuse;
    }
    /* fba_object_plane_header */
    if (head_u(&h, 1) != 1) goto refuse; /* is_intra */
    int fba_object_mask = head_u(&h, 2);
    if (fba_object_mask != 1) goto refuse; /* FAP_PARAMSET_MASK alone: BAP and 0 are the reference's errors */
    int is_frame_rate = head_u(&h, 1), frame_rate = 0, seconds = 0, frequency_offset = 0;
    if (is_frame_rate) {
        frame_rate = head_u(&h, 8);
        seconds = head_u(&h, 4);
        frequency_offset = head_u(&h, 1);
        if (frame_rate == 0 && seconds == 0) goto refuse;
    }
    int is_time_code = head_u(&h, 1), hours = 0, minutes = 0, tc_seconds = 0;
    if (is_time_code) {
        hours = head_u(&h, 5);
        minutes = head_u(&h, 6);
        if (head_u(&h, 1) != 1) goto refuse; /* marker_bit */
        tc_seconds = head_u(&h, 6);
        if (hours > 23 || minutes > 59 || tc_seconds > 59) goto refuse;
    }
    int skip_frames = head_u(&h, 1);
    Py_ssize_t skip = 0;
    if (skip_frames) { /* decode_skip_frames: 4-bit chunks while a chunk is 15 */
        for (;;) {
            int chunk = head_u(&h, 4);
            if (h.short_) goto refuse;
            skip += chunk;
            if (chunk != 15) break;
            if (skip > skip_limit) goto refuse;
        }
    }
    /* fba_object_plane_data, is_intra */
    int fap_quant = head_u(&h, 5);
    char mask_types[NUM_GROUPS], mask[NUM_FAPS];
    for (int g = 0; g < NUM_GROUPS; g++) {
        if (head_u(&h, 1) != 1) goto refuse; /* marker_bit */
        int kind = mask_types[g] = (char)head_u(&h, 2);
        for (int i = GROUP_BOUNDS[g]; i < GROUP_BOUNDS[g + 1]; i++)
            mask[i] = (char)(kind == 1 || kind == 2 ? head_u(&h, 1) : kind == 3);
    }
    int suggested_gender = head_u(&h, 1);
    if (head_u(&h, 1) != 0) goto refuse; /* coding_type 1 (DCT): the reference's UnsupportedError */
    int new_flags[4];
    for (int k = 0; k < 4; k++) new_flags[k] = head_u(&h, 1);
    char codes[4 * NUM_FAPS];
    memset(codes, 0, sizeof codes);
    for (int k = 0; k < 4; k++) { /* decode_new_minmax: is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min */
        if (!new_flags[k]) continue;
        for (int i = 2; i < NUM_FAPS; i++) { /* FAPs 3..68 */
            if (marker_before(i) && head_u(&h, 1) != 1) goto refuse;
            if (mask[i]) codes[k * NUM_FAPS + i] = (char)head_u(&h, 5);
        }
    }
    if (h.short_) goto refuse;
    result = Py_BuildValue("(nNiNiiiNiiiNniy#y#iiNNNNy#)", h.pos, PyBool_FromLong(start_code_seen), fba_object_mask,
                           PyBool_FromLong(is_frame_rate), frame_rate, seconds, frequency_offset,
                           PyBool_FromLong(is_time_code), hours, minutes, tc_seconds, PyBool_FromLong(skip_frames),
                           skip, fap_quant, mask_types, (Py_ssize_t)NUM_GROUPS, mask, (Py_ssize_t)NUM_FAPS,
                           suggested_gender, 0, PyBool_FromLong(new_flags[0]), PyBool_FromLong(new_flags[1]),
                           PyBool_FromLong(new_flags[2]), PyBool_FromLong(new_flags[3]), codes,
                           (Py_ssize_t)sizeof codes);
    goto done;
refuse:
    result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&buffer);
    return result;
}

/* ---- begin_intra in C: what an I plane sets up (i_plane_body on the decoder, encode_i_plane on the encoder) --
 * syntax.CodingState.begin_intra for one I plane: the range codes it sends replace those in force
 * (CodingState.codes, four lists indexed by FAP number), each low-level FAP's I and P range bounds, the sizes of
 * its uniform I model and its adaptive P model, and the seven high-level symbols' P models (fba.md s5 [VD]
 * decode_new_minmax, init_arith).  The plane's columns come from its layout (layout.Layout.i_table: int64s
 * nvis (0 or 3), nexpr (0 or 4), nlow, then (column, step) per high-level symbol and (FAP number, column,
 * step) per low-level FAP); `high` is syntax._high_level_lists(fq) (I minima, I sizes, P minima, P sizes of
 * the 7 symbols) and `bounds` quant.range_bounds(fq).  Each step returns 0, 1 for an input that is not what
 * Python gives (its path then runs), or -1 with an exception set. */
#define NUM_HIGH 7

typedef struct {
    Py_ssize_t nvis, nexpr, nhigh, nlow;
    const int64_t *high_cols; /* (column, step) per high-level symbol */
    const int64_t *low;       /* (FAP number, column, step) per low-level FAP */
    int64_t codes[4][NUM_FAPS + 1], high[4][NUM_HIGH];
    int64_t i_max[NUM_FAPS], i_min[NUM_FAPS], p_max[NUM_FAPS], p_min[NUM_FAPS], i_size[NUM_FAPS], p_size[NUM_FAPS];
} Intra;

static int small_ints(PyObject *seq, int64_t *out, Py_ssize_t count, int64_t lo, int64_t hi) {
    if (!(PyList_CheckExact(seq) || PyTuple_CheckExact(seq)) || PySequence_Fast_GET_SIZE(seq) != count) return 1;
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (Py_ssize_t i = 0; i < count; i++) {
        int overflow;
        if (!PyLong_CheckExact(items[i])) return 1;
        long long v = PyLong_AsLongLongAndOverflow(items[i], &overflow);
        if (v == -1 && PyErr_Occurred()) return -1;
        if (overflow || v < lo || v > hi) return 1;
        out[i] = v;
    }
    return 0;
}

/* The layout table (a UsageError if it does not hold together) */
static int intra_layout(Intra *in, const Py_buffer *table, const char *who) {
    const int64_t *t = table->buf;
    Py_ssize_t n = table->len / (Py_ssize_t)sizeof(int64_t);
    int ok = table->len % (Py_ssize_t)sizeof(int64_t) == 0 && n >= 3;
    if (ok) {
        in->nvis = (Py_ssize_t)t[0], in->nexpr = (Py_ssize_t)t[1], in->nlow = (Py_ssize_t)t[2];
        ok = (in->nvis == 0 || in->nvis == 3) && (in->nexpr == 0 || in->nexpr == 4) && in->nlow >= 0 &&
             in->nlow <= NUM_FAPS - 2 && n == 3 + 2 * (in->nvis + in->nexpr) + 3 * in->nlow;
    }
    if (!ok) {
        PyErr_Format(UsageError_cls, "%s: bad layout table", who);
        return -1;
    }
    in->nhigh = in->nvis + in->nexpr;
    in->high_cols = t + 3;
    in->low = t + 3 + 2 * in->nhigh;
    for (Py_ssize_t i = 0; i < in->nhigh; i++)
        if (in->high_cols[2 * i] < 0 || in->high_cols[2 * i] >= 10 || in->high_cols[2 * i + 1] < 0 ||
            in->high_cols[2 * i + 1] > 31)
            return 1;
    for (Py_ssize_t i = 0; i < in->nlow; i++) {
        const int64_t *e = in->low + 3 * i;
        if (e[0] < 3 || e[0] > NUM_FAPS || e[1] < 10 || e[1] >= NUM_FIELDS || e[2] < 0 || e[2] > (1 << 20)) return 1;
    }
    return 0;
}

/* The codes in force, with the plane's (`sent[k][i]`: list k's code of the i-th low-level FAP, for each list
 * k whose bit is set in `flags`), and what begin_intra derives from them.  `codes_arg` is not changed here. */
static int intra_begin(Intra *in, PyObject *codes_arg, const int64_t (*sent)[NUM_FAPS], int flags,
                       PyObject *bounds_arg, PyObject *high_arg) {
    int64_t bound[32];
    int bad = !PyList_CheckExact(codes_arg) || PyList_GET_SIZE(codes_arg) != 4 || !PyTuple_CheckExact(bounds_arg) ||
              !PyTuple_CheckExact(high_arg) || PyTuple_GET_SIZE(high_arg) != 4;
    for (int k = 0; k < 4 && !bad; k++) { /* lists, which intra_commit changes */
        PyObject *column = PyList_GET_ITEM(codes_arg, k);
        bad = PyList_CheckExact(column) ? small_ints(column, in->codes[k], NUM_FAPS + 1, 0, 31) : 1;
    }
    if (!bad) bad = small_ints(bounds_arg, bound, 32, 0, 1 << 20);
    for (int k = 0; k < 4 && !bad; k++) bad = small_ints(PyTuple_GET_ITEM(high_arg, k), in->high[k], NUM_HIGH, -Q1, Q1);
    if (bad) return bad;
    for (int k = 0; k < NUM_HIGH; k++)
        if (in->high[1][k] < 1 || in->high[1][k] > MAX_UNIFORM || in->high[3][k] < 1 || in->high[3][k] > MAX_FREQUENCY)
            return 1;
    for (int k = 0; k < 4; k++) {
        if (!(flags >> k & 1)) continue;
        for (Py_ssize_t i = 0; i < in->nlow; i++) {
            if (sent[k][i] < 0 || sent[k][i] > 31) return 1;
            in->codes[k][in->low[3 * i]] = sent[k][i];
        }
    }
    for (Py_ssize_t i = 0; i < in->nlow; i++) {
        int64_t n = in->low[3 * i];
        in->i_max[i] = bound[in->codes[0][n]];
        in->i_min[i] = -bound[in->codes[1][n]];
        in->p_max[i] = bound[in->codes[2][n]];
        in->p_min[i] = -bound[in->codes[3][n]];
        in->i_size[i] = in->i_max[i] - in->i_min[i] + 1;
        in->p_size[i] = in->p_max[i] - in->p_min[i] + 1;
        if (in->i_size[i] < 1 || in->i_size[i] > MAX_UNIFORM || in->p_size[i] < 1 || in->p_size[i] > MAX_FREQUENCY)
            return 1;
    }
    return 0;
}

/* begin_intra's results for CodingState.set_intra: i_max, i_min, p_max, p_min, i_sizes, the low-level FAPs'
 * fresh P models, the high-level ones (new references in out[0..6], or -1 with nothing kept). */
static int intra_results(const Intra *in, PyObject **out) {
    const int64_t *columns[5] = {in->i_max, in->i_min, in->p_max, in->p_min, in->i_size};
    for (int k = 0; k < 7; k++) out[k] = NULL;
    for (int k = 0; k < 5; k++)
        if ((out[k] = int64_list(columns[k], in->nlow)) == NULL) goto fail;
    if ((out[5] = PyList_New(in->nlow)) == NULL || (out[6] = PyList_New(NUM_HIGH)) == NULL) goto fail;
    for (Py_ssize_t i = 0; i < in->nlow; i++) {
        PyObject *model = model_of_size(in->p_size[i]);
        if (model == NULL) goto fail;
        PyList_SET_ITEM(out[5], i, model);
    }
    for (int k = 0; k < NUM_HIGH; k++) {
        PyObject *model = model_of_size(in->high[3][k]);
        if (model == NULL) goto fail;
        PyList_SET_ITEM(out[6], k, model);
    }
    return 0;
fail:
    for (int k = 0; k < 7; k++) Py_CLEAR(out[k]);
    return -1;
}

/* The plane's codes into CodingState.codes (after everything else has succeeded).  The lists are looked up
 * afresh, with their bounds checked: a finalizer run by an allocation since intra_begin read them may have
 * changed them. */
static int intra_commit(const Intra *in, PyObject *codes_arg, int flags) {
    for (int k = 0; k < 4; k++) {
        if (!(flags >> k & 1)) continue;
        PyObject *column = PyList_GetItem(codes_arg, k);
        if (column == NULL) return -1;
        if (!PyList_Check(column)) {
            PyErr_SetString(PyExc_RuntimeError, "the codes in force changed while an I plane was coded");
            return -1;
        }
        for (Py_ssize_t i = 0; i < in->nlow; i++) {
            Py_ssize_t n = (Py_ssize_t)in->low[3 * i];
            PyObject *code = PyLong_FromLongLong(in->codes[k][n]);
            if (code == NULL || PyList_SetItem(column, n, code) < 0) return -1;
        }
    }
    return 0;
}

/* ---- i_plane_body: an I plane after its header (stream_decoder.StreamDecoder._compiled_i_plane) -----------
 * What begin_intra, decode_ifap and layout.apply_levels do for an I plane whose header i_plane_head read
 * (14496-2 s6.2.10 decode_ifap; fba.md s5 [VD] dequant): begin_intra above with the codes the header read
 * (`new_codes`: i_plane_head's 4 x 68 bytes, by FAP number), the viseme, expression and FAP segments with
 * their 1-bit fields and the uniform I models, the levels dequantised into `recon`, and the P-plane tables of
 * fast_planes.FastPPlanes._compiled_tables_for (`p_high`, `p_low`: layout.p_tables, whose bases, 0, are
 * filled in).  None, with nothing changed, when a segment or a field fails (the reference path then reads the
 * plane and raises its error) or an input is not what Python gives. */

/* decode_core over uniform models of the given sizes; 1 when the segment fails as the stream's data can
 * make it (EndOfStream, StuffingError: the reference path raises it), -1 on any other error. */
static int uniform_segment(BitSource *r, const int64_t *sizes, Py_ssize_t count, int64_t *symbols, Py_ssize_t *pos) {
    SegmentModel models[NUM_FAPS];
    for (Py_ssize_t i = 0; i < count; i++) {
        models[i].adaptive = NULL;
        models[i].size = sizes[i];
    }
    Py_ssize_t end = decode_core(r, *pos, models, count, symbols, NULL);
    if (end < 0) {
        if (!PyErr_ExceptionMatches(EndOfStream_cls) && !PyErr_ExceptionMatches(StuffingError_cls)) return -1;
        PyErr_Clear();
        return 1;
    }
    *pos = end;
    return 0;
}

/* A copy of a P table (layout.p_tables, entries of `width` values) with each entry's base (its value 2) set to
 * minimum x multiplier (its value 1); NULL with an exception, or Py_None to refuse. */
static PyObject *p_table_with_bases(PyObject *table, Py_ssize_t entries, Py_ssize_t width, const int64_t *minima) {
    PyObject *out = PyList_GetSlice(table, 0, PY_SSIZE_T_MAX);
    for (Py_ssize_t i = 0; out != NULL && i < entries; i++) {
        PyObject *mult = PyList_GET_ITEM(out, width * i + 1);
        long m = PyLong_CheckExact(mult) ? PyLong_AsLong(mult) : -1;
        if (m < 0 || m > (1 << 20)) {
            PyErr_Clear();
            Py_DECREF(out);
            return Py_NewRef(Py_None);
        }
        PyObject *base = PyLong_FromLongLong(minima[i] * m);
        if (base == NULL || PyList_SetItem(out, width * i + 2, base) < 0) Py_CLEAR(out);
    }
    return out;
}

static PyObject *fbacore_i_plane_body(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer buffer, new_codes, layout_buf;
    Py_ssize_t nbits, pos;
    int flags;
    PyObject *codes_arg, *bounds_arg, *high_arg, *recon_arg, *p_high_arg, *p_low_arg;
    if (!PyArg_ParseTuple(args, "y*nny*iOy*OOO!O!O!:i_plane_body", &buffer, &nbits, &pos, &new_codes, &flags,
                          &codes_arg, &layout_buf, &bounds_arg, &high_arg, &PyList_Type, &recon_arg, &PyList_Type,
                          &p_high_arg, &PyList_Type, &p_low_arg))
        return NULL;
    PyObject *result = NULL, *kept[7] = {NULL, NULL, NULL, NULL, NULL, NULL, NULL}, *p_high = NULL, *p_low = NULL;
    Intra in;
    int state;
    if (nbits < 0 || nbits > buffer.len * 8 || pos < 0 || pos > nbits || new_codes.len != 4 * NUM_FAPS) {
        PyErr_SetString(UsageError_cls, "i_plane_body: bad position or codes");
        goto done;
    }
    if ((state = intra_layout(&in, &layout_buf, "i_plane_body")) != 0) goto refused;
    int64_t recon_now[NUM_FIELDS], sent[4][NUM_FAPS];
    for (int k = 0; k < 4; k++)
        for (Py_ssize_t i = 0; i < in.nlow; i++)
            sent[k][i] = ((const unsigned char *)new_codes.buf)[k * NUM_FAPS + in.low[3 * i] - 1];
    if ((state = intra_begin(&in, codes_arg, sent, flags, bounds_arg, high_arg)) != 0) goto refused;
    if ((state = small_ints(recon_arg, recon_now, NUM_FIELDS, -RECON_LIMIT + 1, RECON_LIMIT - 1)) != 0) goto refused;
    if (PyList_GET_SIZE(p_high_arg) != 6 * in.nhigh || PyList_GET_SIZE(p_low_arg) != 3 * in.nlow) goto refuse;
    /* decode_ifap: the segments with the uniform I models, and their 1-bit fields */
    const unsigned char *data = buffer.buf;
    int64_t symbols[NUM_HIGH + NUM_FAPS], defs[3] = {0, 0, 0};
    if (in.nvis) {
        BitSource r = {data, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
        if ((state = uniform_segment(&r, in.high[1], 3, symbols, &pos)) != 0) goto refused;
        if (pos >= nbits) goto refuse;
        defs[0] = (int64_t)peek_bits(data, nbits, pos, 1);
        pos += 1;
    }
    if (in.nexpr) {
        BitSource r = {data, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
        if ((state = uniform_segment(&r, in.high[1] + 3, 4, symbols + in.nvis, &pos)) != 0) goto refused;
        if (pos + 2 > nbits) goto refuse;
        uint64_t pair = peek_bits(data, nbits, pos, 2);
        defs[1] = (int64_t)(pair >> 1);
        defs[2] = (int64_t)(pair & 1);
        pos += 2;
    }
    {
        BitSource r = {data, buffer.len, nbits, pos, 0, 0, 0, -1, -1, -1};
        if ((state = uniform_segment(&r, in.i_size, in.nlow, symbols + in.nhigh, &pos)) != 0) goto refused;
    }
    /* apply_levels, is_intra: value = dequant(symbol + minimum, step); a select outside its range (which an I
     * plane's ranges cannot give) is the reference's error */
    int64_t recon[NUM_FIELDS], high_min[NUM_HIGH], p_high_min[NUM_HIGH];
    memcpy(recon, recon_now, sizeof recon);
    for (Py_ssize_t i = 0; i < in.nhigh; i++) { /* the segment's symbol i is the high-level symbol `symbol` */
        Py_ssize_t symbol = i < in.nvis ? i : 3 + (i - in.nvis);
        high_min[i] = in.high[0][symbol];
        p_high_min[i] = in.high[2][symbol];
        int64_t q = symbols[i] + high_min[i], step = in.high_cols[2 * i + 1], value = step ? q * step : q;
        int64_t select[3]; /* has bounds, min, max (layout.p_tables) */
        for (int j = 0; j < 3; j++) {
            PyObject *item = PyList_GET_ITEM(p_high_arg, 6 * i + 3 + j);
            if (!PyLong_CheckExact(item)) goto refuse;
            select[j] = PyLong_AsLongLong(item);
            if (select[j] == -1 && PyErr_Occurred()) goto done;
        }
        if (select[0] && (value < select[1] || value > select[2])) goto refuse;
        recon[in.high_cols[2 * i]] = value;
    }
    if (in.nvis) recon[3] = defs[0];
    if (in.nexpr) {
        recon[8] = defs[1];
        recon[9] = defs[2];
    }
    for (Py_ssize_t i = 0; i < in.nlow; i++) {
        int64_t q = symbols[in.nhigh + i] + in.i_min[i], step = in.low[3 * i + 2];
        recon[in.low[3 * i + 1]] = step ? q * step : q;
    }
    /* what Python keeps: begin_intra's results, the P tables with their bases */
    if (intra_results(&in, kept) < 0) goto done;
    if ((p_high = p_table_with_bases(p_high_arg, in.nhigh, 6, p_high_min)) == NULL ||
        (p_low = p_table_with_bases(p_low_arg, in.nlow, 3, in.p_min)) == NULL)
        goto done;
    if (p_high == Py_None || p_low == Py_None) goto refuse;
    /* nothing can fail now but an allocation: the state changes */
    if (intra_commit(&in, codes_arg, flags) < 0) goto done;
    for (Py_ssize_t i = 0; i < NUM_FIELDS; i++) {
        if (recon[i] == recon_now[i]) continue;
        PyObject *v = PyLong_FromLongLong(recon[i]);
        if (v == NULL || PyList_SetItem(recon_arg, i, v) < 0) goto done;
    }
    result = Py_BuildValue("(nOOOOOOOOO)", pos, kept[0], kept[1], kept[2], kept[3], kept[4], kept[5], kept[6], p_high,
                           p_low);
    goto done;
refused:
    if (state < 0) goto done;
refuse:
    result = Py_NewRef(Py_None);
done:
    for (int k = 0; k < 7; k++) Py_XDECREF(kept[k]);
    Py_XDECREF(p_high);
    Py_XDECREF(p_low);
    PyBuffer_Release(&buffer);
    PyBuffer_Release(&new_codes);
    PyBuffer_Release(&layout_buf);
    return result;
}

/* ---- encode_i_plane: an I plane written (encoder._compiled_i_payload) --------------------------------------
 * What encoder._i_payload writes for an I plane, and the state it leaves: fba_object_plane_header (is_intra 1,
 * fba_object_mask 01, the frame rate, the time code, the skip count in 4-bit chunks) and fba_object_plane_data
 * up to its segments (fap_quant, each group's marker bit, mask type and mask bits, suggested_gender 0,
 * coding_type 0, all four is_*_new_* flags set and their range lists with the marker bits of decode_new_minmax),
 * then begin_intra above, then decode_ifap's segments with the uniform I models and their 1-bit fields
 * (14496-2 s6.2.10; fba.md s5, s6 [VE]).
 *
 * header: int64s (frame_rate, seconds, frequency_offset, is_time_code, hours, minutes, seconds, skip,
 * skip_limit); mask_types: 10 bytes; mask: 68 bytes 0/1 (the layout's); new_codes: 4 bytes per low-level FAP
 * in the layout's order (i_max, i_min, p_max, p_min codes, as encoder._range_codes chose them); the levels of
 * the viseme, expression and FAP segments (lists) and the 3 one-bit fields.  Returns (bits, ends, segments) as
 * encode_p_run does for a run of one plane, then begin_intra's results; None, with nothing changed, for
 * anything _i_payload refuses (a field that does not fit, a level outside its I range): the reference writer
 * then writes the plane, and raises what it raises. */
static PyObject *fbacore_encode_i_plane(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer header_buf, types_buf, mask_buf, codes_buf, layout_buf;
    PyObject *codes_arg, *bounds_arg, *high_arg, *vis_arg, *expr_arg, *low_arg, *defs_arg;
    int fap_quant;
    if (!PyArg_ParseTuple(args, "y*iy*y*y*Oy*OOOOOO:encode_i_plane", &header_buf, &fap_quant, &types_buf, &mask_buf,
                          &codes_buf, &codes_arg, &layout_buf, &bounds_arg, &high_arg, &vis_arg, &expr_arg, &low_arg,
                          &defs_arg))
        return NULL;
    PyObject *result = NULL, *kept[7] = {NULL, NULL, NULL, NULL, NULL, NULL, NULL};
    BitSink w = {NULL, 0, 0, 0, 0};
    Intra in;
    int state;
    if (header_buf.len != 9 * (Py_ssize_t)sizeof(int64_t) || types_buf.len != NUM_GROUPS || mask_buf.len != NUM_FAPS) {
        PyErr_SetString(UsageError_cls, "encode_i_plane: bad header, mask types or mask");
        goto done;
    }
    if ((state = intra_layout(&in, &layout_buf, "encode_i_plane")) != 0) goto refused;
    if (codes_buf.len != 4 * in.nlow) {
        PyErr_SetString(UsageError_cls, "encode_i_plane: 4 range codes per low-level FAP");
        goto done;
    }
    int64_t h[9];
    memcpy(h, header_buf.buf, sizeof h);
    const unsigned char *types = types_buf.buf, *mask = mask_buf.buf, *sent_codes = codes_buf.buf;
    /* the fields _i_payload refuses: its values must fit their bits, the frame rate not 0 fps, a time code
     * not reserved, the skip within its limit; the groups as their types say; the layout's own mask */
    if (h[0] < 0 || h[0] > 255 || h[1] < 0 || h[1] > 15 || h[2] < 0 || h[2] > 1 || (h[0] == 0 && h[1] == 0) ||
        h[3] < 0 || h[3] > 1 || h[4] < 0 || h[4] > 23 || h[5] < 0 || h[5] > 59 || h[6] < 0 || h[6] > 59 || h[7] < 0 ||
        h[8] < 0 || h[8] > ((int64_t)1 << 24) || h[7] > h[8] + 15 || fap_quant < 0 || fap_quant > 31)
        goto refuse; /* (a skip past its limit by more than a chunk: the loop below would refuse it too; the
                      * limit is at most MAX_FRAMES, so that the chunks are a few megabits at the most) */
    for (int g = 0; g < NUM_GROUPS; g++) {
        if (types[g] > 3) goto refuse;
        for (int i = GROUP_BOUNDS[g]; i < GROUP_BOUNDS[g + 1]; i++)
            if (mask[i] > 1 || ((types[g] == 0 || types[g] == 3) && mask[i] != (types[g] == 3))) goto refuse;
    }
    {
        Py_ssize_t masked = 0, at = 0;
        for (int i = 2; i < NUM_FAPS; i++) masked += mask[i];
        if (masked != in.nlow || (mask[0] ? 3 : 0) != in.nvis || (mask[1] ? 4 : 0) != in.nexpr) goto refuse;
        for (int i = 2; i < NUM_FAPS; i++)
            if (mask[i] && in.low[3 * at++] != i + 1) goto refuse;
    }
    int64_t sent[4][NUM_FAPS];
    for (Py_ssize_t i = 0; i < in.nlow; i++)
        for (int k = 0; k < 4; k++) sent[k][i] = sent_codes[4 * i + k];
    if ((state = intra_begin(&in, codes_arg, sent, 15, bounds_arg, high_arg)) != 0) goto refused;
    /* the levels as symbols of the uniform I models, and the 1-bit fields */
    int64_t symbols[NUM_HIGH + NUM_FAPS], mins[NUM_HIGH + NUM_FAPS], sizes[NUM_HIGH + NUM_FAPS], defs[3];
    SegmentModel models[NUM_HIGH + NUM_FAPS];
    for (Py_ssize_t i = 0; i < in.nhigh; i++) {
        Py_ssize_t symbol = i < in.nvis ? i : 3 + (i - in.nvis);
        mins[i] = in.high[0][symbol];
        sizes[i] = in.high[1][symbol];
    }
    for (Py_ssize_t i = 0; i < in.nlow; i++) {
        mins[in.nhigh + i] = in.i_min[i];
        sizes[in.nhigh + i] = in.i_size[i];
    }
    if ((state = small_ints(defs_arg, defs, 3, 0, 1)) != 0 ||
        (in.nvis && (state = small_ints(vis_arg, symbols, 3, -Q1, Q1)) != 0) ||
        (in.nexpr && (state = small_ints(expr_arg, symbols + in.nvis, 4, -Q1, Q1)) != 0) ||
        (state = small_ints(low_arg, symbols + in.nhigh, in.nlow, -Q1, Q1)) != 0)
        goto refused;
    for (Py_ssize_t i = 0; i < in.nhigh + in.nlow; i++) {
        symbols[i] -= mins[i];
        if (symbols[i] < 0 || symbols[i] >= sizes[i]) goto refuse; /* the reference's encode_segment raises */
        models[i].adaptive = NULL;
        models[i].size = sizes[i];
    }
    /* fba_object_plane_header, I plane */
    if (sink_open(&w) < 0) goto done;
    int skip_frames = h[7] > 0;
    if (put_field(&w, 0xB, 4) < 0 || /* is_intra 1, fba_object_mask 01, is_frame_rate 1 */
        put_field(&w, (uint64_t)h[0], 8) < 0 || put_field(&w, (uint64_t)h[1], 4) < 0 ||
        put_field(&w, (uint64_t)h[2], 1) < 0 || put_field(&w, (uint64_t)h[3], 1) < 0)
        goto done;
    if (h[3] && (put_field(&w, (uint64_t)h[4], 5) < 0 || put_field(&w, (uint64_t)h[5], 6) < 0 ||
                 put_field(&w, 1, 1) < 0 || put_field(&w, (uint64_t)h[6], 6) < 0))
        goto done;
    if (put_field(&w, (uint64_t)skip_frames, 1) < 0) goto done;
    for (int64_t left = h[7], total = 0; skip_frames;) { /* decode_skip_frames' chunks: 15s, then one below */
        int64_t chunk = left < 15 ? left : 15;
        if (put_field(&w, (uint64_t)chunk, 4) < 0) goto done;
        left -= chunk;
        total += chunk;
        if (chunk != 15) break;
        if (total > h[8]) goto refuse; /* the reference raises at the next chunk */
    }
    /* fba_object_plane_data up to the segments */
    if (put_field(&w, (uint64_t)fap_quant, 5) < 0) goto done;
    for (int g = 0; g < NUM_GROUPS; g++) {
        if (put_field(&w, 4 | types[g], 3) < 0) goto done; /* marker_bit, fap_mask_type */
        if (types[g] == 1 || types[g] == 2)
            for (int i = GROUP_BOUNDS[g]; i < GROUP_BOUNDS[g + 1]; i++)
                if (put_field(&w, mask[i], 1) < 0) goto done;
    }
    if (put_field(&w, 0x0F, 6) < 0) goto done; /* suggested_gender 0, coding_type 0, the four is_*_new_* flags */
    for (int k = 0; k < 4; k++) /* decode_new_minmax: FAPs 3..68, a marker bit where the groups put one */
        for (int i = 2; i < NUM_FAPS; i++) {
            if (marker_before(i) && put_field(&w, 1, 1) < 0) goto done;
            if (mask[i] && put_field(&w, (uint64_t)in.codes[k][i + 1], 5) < 0) goto done;
        }
    /* decode_ifap: the segments, each followed by its 1-bit fields */
    Int64s segs = {NULL, 0, 0};
    struct {
        int on;
        Py_ssize_t first, count;
    } parts[3] = {{in.nvis > 0, 0, in.nvis}, {in.nexpr > 0, in.nvis, in.nexpr}, {1, in.nhigh, in.nlow}};
    for (int part = 0; part < 3; part++) {
        if (!parts[part].on) continue;
        int64_t seg[3] = {w.nbits, 0, 0};
        if (encode_core(&w, models + parts[part].first, parts[part].count, symbols + parts[part].first, &seg[2]) < 0 ||
            (seg[1] = w.nbits, push_int64s(&segs, seg, 3) < 0)) {
            PyMem_Free(segs.items);
            goto done;
        }
        if ((part == 0 && put_raw(&w, (int)defs[0]) < 0) ||
            (part == 1 && (put_raw(&w, (int)defs[1]) < 0 || put_raw(&w, (int)defs[2]) < 0))) {
            PyMem_Free(segs.items);
            goto done;
        }
    }
    int64_t end = w.nbits;
    Int64s ends = {&end, 1, 1};
    PyObject *bits = PyBytes_FromStringAndSize((const char *)w.buf, (w.nbits + 7) >> 3);
    PyObject *ends_out = bits ? int64_bytes(&ends) : NULL, *segs_out = ends_out ? int64_bytes(&segs) : NULL;
    PyMem_Free(segs.items);
    if (segs_out != NULL && intra_results(&in, kept) == 0 && intra_commit(&in, codes_arg, 15) == 0)
        result = Py_BuildValue("(OOOOOOOOOO)", bits, ends_out, segs_out, kept[0], kept[1], kept[2], kept[3], kept[4],
                               kept[5], kept[6]);
    Py_XDECREF(bits);
    Py_XDECREF(ends_out);
    Py_XDECREF(segs_out);
    goto done;
refused:
    if (state < 0) goto done;
refuse:
    result = Py_NewRef(Py_None);
done:
    for (int k = 0; k < 7; k++) Py_XDECREF(kept[k]);
    PyMem_Free(w.buf);
    PyBuffer_Release(&header_buf);
    PyBuffer_Release(&types_buf);
    PyBuffer_Release(&mask_buf);
    PyBuffer_Release(&codes_buf);
    PyBuffer_Release(&layout_buf);
    return result;
}

/* ---- p_levels: the encoder's P-plane quantiser (encoder._PLevels) ----------------------------------------
 *
 * (fba.md s5 [VE] quant) The level of each coded field of a P plane: the quantised difference between the
 * frame and the decoder state, rounded half toward zero at |d| <= step / 2, else up; step 0 is lossless.
 * None when a level leaves its P range (the encoder then codes an I plane); NotImplemented when a value is
 * beyond what this function takes (|value| >= 2**40), so that Python's path decides.
 */

#define LEVEL_VALUE_LIMIT ((int64_t)1 << 40)

static int load_row(PyObject *list, int64_t *out) {
    for (Py_ssize_t i = 0; i < NUM_FIELDS; i++) {
        int overflow;
        PyObject *item = PyList_GET_ITEM(list, i);
        if (!PyLong_CheckExact(item)) return 1; /* no __index__ runs: Python's path takes it */
        long long v = PyLong_AsLongLongAndOverflow(item, &overflow);
        if (v == -1 && PyErr_Occurred()) return -1;
        if (overflow || v >= LEVEL_VALUE_LIMIT || v <= -LEVEL_VALUE_LIMIT) return 1;
        out[i] = v;
    }
    return 0;
}

static inline int64_t quant_level(int64_t d, int64_t step, int64_t half) {
    if (!step) return d;
    int64_t a = d < 0 ? -d : d;
    int64_t q;
    if (a + half <= 0xFFFFFFFF && step >= 2 && step <= Q1) /* exact below 2**32 (division_misses) */
        q = (int64_t)mul_high((uint64_t)(a + half), RECIPROCAL[step]);
    else if (step == 1) q = a + half;
    else if (a + half <= 0xFFFFFFFF && step <= 0xFFFFFFFF) q = (uint32_t)(a + half) / (uint32_t)step; /* cheaper */
    else q = (a + half) / step;
    q = a <= half ? 0 : q; /* a select: whether a level is 0 is the data's */
    return d < 0 ? -q : q;
}

static PyObject *fbacore_p_levels(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *x_arg, *recon_arg, *high_arg, *low_arg;
    long long limit;
    Py_ssize_t nvis;
    if (!PyArg_ParseTuple(args, "O!O!O!O!Ln:p_levels", &PyList_Type, &x_arg, &PyList_Type, &recon_arg, &PyList_Type,
                          &high_arg, &PyList_Type, &low_arg, &limit, &nvis))
        return NULL;
    Py_ssize_t nhigh = PyList_GET_SIZE(high_arg) / 4, nlow = PyList_GET_SIZE(low_arg) / 3;
    if (PyList_GET_SIZE(x_arg) != NUM_FIELDS || PyList_GET_SIZE(recon_arg) != NUM_FIELDS || nhigh > 7 || nvis < 0 ||
        nvis > nhigh || nlow > NUM_FIELDS || PyList_GET_SIZE(high_arg) != 4 * nhigh ||
        PyList_GET_SIZE(low_arg) != 3 * nlow) {
        PyErr_SetString(UsageError_cls, "p_levels: bad rows or tables");
        return NULL;
    }
    int64_t x[NUM_FIELDS], recon[NUM_FIELDS], high[4 * 7], low[3 * NUM_FIELDS], levels[7 + NUM_FIELDS];
    int loaded = load_row(x_arg, x);
    if (loaded == 0) loaded = load_row(recon_arg, recon);
    if (loaded < 0) return NULL;
    if (loaded > 0) Py_RETURN_NOTIMPLEMENTED;
    if (load_int64s(high_arg, high, 4 * nhigh, "p_levels high-level table") < 0 ||
        load_int64s(low_arg, low, 3 * nlow, "p_levels low-level table") < 0)
        return NULL;
    for (Py_ssize_t i = 0; i < nhigh; i++)
        if (high[4 * i] < 0 || high[4 * i] >= NUM_FIELDS || high[4 * i + 1] < 0 || high[4 * i + 1] > LEVEL_VALUE_LIMIT)
            goto bad_table;
    for (Py_ssize_t i = 0; i < nlow; i++)
        if (low[3 * i] < 0 || low[3 * i] >= NUM_FIELDS || low[3 * i + 1] < 0 || low[3 * i + 1] > LEVEL_VALUE_LIMIT ||
            low[3 * i + 2] != low[3 * i + 1] >> 1)
            goto bad_table;
    for (Py_ssize_t i = 0; i < nhigh; i++) {
        const int64_t *h = high + 4 * i;
        int64_t q = quant_level(x[h[0]] - recon[h[0]], h[1], h[1] >> 1);
        if (q < h[2] || q > h[3]) Py_RETURN_NONE;
        levels[i] = q;
    }
    for (Py_ssize_t i = 0; i < nlow; i++) {
        const int64_t *l = low + 3 * i;
        int64_t q = quant_level(x[l[0]] - recon[l[0]], l[1], l[2]);
        if (q > limit || q < -limit) Py_RETURN_NONE;
        levels[nhigh + i] = q;
    }
    PyObject *parts[3] = {PyList_New(nvis), PyList_New(nhigh - nvis), PyList_New(nlow)};
    Py_ssize_t starts[3] = {0, nvis, nhigh}, counts[3] = {nvis, nhigh - nvis, nlow};
    for (int part = 0; part < 3; part++) {
        if (parts[part] == NULL) goto fail;
        for (Py_ssize_t i = 0; i < counts[part]; i++) {
            PyObject *v = PyLong_FromLongLong(levels[starts[part] + i]);
            if (v == NULL) goto fail;
            PyList_SET_ITEM(parts[part], i, v);
        }
    }
    return Py_BuildValue("NNN", parts[0], parts[1], parts[2]);
fail:
    for (int part = 0; part < 3; part++) Py_XDECREF(parts[part]);
    return NULL;
bad_table:
    PyErr_SetString(UsageError_cls, "p_levels: bad table");
    return NULL;
}

/* ---- apply_p_levels: a P plane's levels applied to the decoder state (layout.apply_p_levels) --------------
 *
 * (fba.md s5 [VD] dequant, prediction) value = state + level * multiplier, for the high-level fields
 * (select fields checked against their ranges) and the low-level FAPs (checked against int32); the 1-bit
 * fields as sent.  Every value is computed and checked before the state changes.  False when a check fails
 * (Python's apply_levels then raises its error), NotImplemented when the arguments are not what this
 * function takes (lengths that differ from the tables, values beyond 2**40): Python's path runs.
 */

static int load_levels(PyObject *seq, int64_t *out, Py_ssize_t count) {
    if (!PyList_Check(seq) || PyList_GET_SIZE(seq) != count) return 1;
    for (Py_ssize_t i = 0; i < count; i++) {
        int overflow;
        PyObject *item = PyList_GET_ITEM(seq, i);
        if (!PyLong_CheckExact(item)) return 1;
        long long v = PyLong_AsLongLongAndOverflow(item, &overflow);
        if (v == -1 && PyErr_Occurred()) return -1;
        if (overflow || v >= LEVEL_VALUE_LIMIT || v <= -LEVEL_VALUE_LIMIT) return 1;
        out[i] = v;
    }
    return 0;
}

static PyObject *fbacore_apply_p_levels(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *recon_arg, *high_arg, *low_arg, *vis_arg, *expr_arg, *faps_arg, *defs_arg;
    int has_vis, has_expr;
    if (!PyArg_ParseTuple(args, "O!O!O!OOOOpp:apply_p_levels", &PyList_Type, &recon_arg, &PyList_Type, &high_arg,
                          &PyList_Type, &low_arg, &vis_arg, &expr_arg, &faps_arg, &defs_arg, &has_vis, &has_expr))
        return NULL;
    Py_ssize_t nhigh = PyList_GET_SIZE(high_arg) / 6, nlow = PyList_GET_SIZE(low_arg) / 3;
    if (PyList_GET_SIZE(recon_arg) != NUM_FIELDS || nhigh > 7 || nlow > NUM_FIELDS ||
        PyList_GET_SIZE(high_arg) != 6 * nhigh || PyList_GET_SIZE(low_arg) != 3 * nlow) {
        PyErr_SetString(UsageError_cls, "apply_p_levels: bad state or tables");
        return NULL;
    }
    int64_t recon[NUM_FIELDS], high[6 * 7], low[3 * NUM_FIELDS], levels[7 + NUM_FIELDS], defs[3];
    Py_ssize_t nvis = PyList_Check(vis_arg) ? PyList_GET_SIZE(vis_arg) : -1;
    int loaded = load_row(recon_arg, recon);
    if (loaded == 0 && (nvis < 0 || nvis > nhigh)) loaded = 1;
    if (loaded == 0) loaded = load_levels(vis_arg, levels, nvis);
    if (loaded == 0) loaded = load_levels(expr_arg, levels + nvis, nhigh - nvis);
    if (loaded == 0) loaded = load_levels(faps_arg, levels + nhigh, nlow);
    if (loaded == 0) {
        PyObject *fast = PySequence_Fast(defs_arg, "defs");
        if (fast == NULL) return NULL;
        loaded = PySequence_Fast_GET_SIZE(fast) == 3 ? 0 : 1;
        for (Py_ssize_t i = 0; loaded == 0 && i < 3; i++) {
            int overflow;
            PyObject *item = PySequence_Fast_GET_ITEM(fast, i);
            if (!PyLong_CheckExact(item)) {
                loaded = 1;
                break;
            }
            defs[i] = PyLong_AsLongLongAndOverflow(item, &overflow);
            if (defs[i] == -1 && PyErr_Occurred()) loaded = -1;
            else if (overflow || defs[i] >= LEVEL_VALUE_LIMIT || defs[i] <= -LEVEL_VALUE_LIMIT) loaded = 1;
        }
        Py_DECREF(fast);
    }
    if (loaded < 0) return NULL;
    if (loaded > 0) Py_RETURN_NOTIMPLEMENTED;
    if (load_int64s(high_arg, high, 6 * nhigh, "apply_p_levels high-level table") < 0 ||
        load_int64s(low_arg, low, 3 * nlow, "apply_p_levels low-level table") < 0)
        return NULL;
    for (Py_ssize_t i = 0; i < nhigh; i++)
        if (high[6 * i] < 0 || high[6 * i] >= NUM_FIELDS || high[6 * i + 1] < 0 || high[6 * i + 1] > (1 << 20) ||
            high[6 * i + 2] != 0)
            goto bad_table;
    for (Py_ssize_t i = 0; i < nlow; i++)
        if (low[3 * i] < 0 || low[3 * i] >= NUM_FIELDS || low[3 * i + 1] < 0 || low[3 * i + 1] > (1 << 20) ||
            low[3 * i + 2] != 0)
            goto bad_table;
    int64_t values[7 + NUM_FIELDS]; /* |state|, |level| < 2**40 and multipliers <= 2**20: no overflow */
    for (Py_ssize_t i = 0; i < nhigh; i++) {
        const int64_t *h = high + 6 * i;
        values[i] = recon[h[0]] + levels[i] * h[1];
        if (h[3] && (values[i] < h[4] || values[i] > h[5])) Py_RETURN_FALSE;
    }
    for (Py_ssize_t i = 0; i < nlow; i++) {
        const int64_t *l = low + 3 * i;
        values[nhigh + i] = recon[l[0]] + levels[nhigh + i] * l[1];
        if (values[nhigh + i] < INT32_MIN_VALUE || values[nhigh + i] > INT32_MAX_VALUE) Py_RETURN_FALSE;
    }
    PyObject *items[7 + NUM_FIELDS + 3] = {NULL};
    int cols[7 + NUM_FIELDS + 3];
    int64_t news[7 + NUM_FIELDS + 3];
    Py_ssize_t n = 0;
    for (Py_ssize_t i = 0; i < nhigh; i++) {
        cols[n] = (int)high[6 * i];
        news[n++] = values[i];
    }
    if (has_vis) {
        cols[n] = 3;
        news[n++] = defs[0];
    }
    if (has_expr) {
        cols[n] = 8;
        news[n++] = defs[1];
        cols[n] = 9;
        news[n++] = defs[2];
    }
    for (Py_ssize_t i = 0; i < nlow; i++) {
        cols[n] = (int)low[3 * i];
        news[n++] = values[nhigh + i];
    }
    for (Py_ssize_t i = 0; i < n; i++) { /* every new int first: nothing changes if one cannot be made */
        PyObject *v = PyLong_FromLongLong(news[i]);
        if (v == NULL) {
            for (Py_ssize_t j = 0; j < i; j++) Py_DECREF(items[j]);
            return NULL;
        }
        items[i] = v;
    }
    int set = 1; /* the list was read above: no Python code has run since (PyLong_FromLongLong runs none) */
    for (Py_ssize_t i = 0; i < n; i++)
        if (set) set = PyList_SetItem(recon_arg, cols[i], items[i]) == 0;
        else Py_DECREF(items[i]);
    if (!set) return NULL;
    Py_RETURN_TRUE;
bad_table:
    PyErr_SetString(UsageError_cls, "apply_p_levels: bad table");
    return NULL;
}

/* ---- plan_p_run: the encoder's closed loop over a run of P frames (encoder.plan) ---------------------------
 *
 * The steps of encoder.plan for each frame from k0 while the frame is an ordinary P plane or a skipped frame:
 * its mask is the run's (else an I plane is due), its levels fit their P ranges (_PLevels), and, unless it
 * repeats the last plane (skip_frames and _holds: it is skipped), the intra period has not run out and the
 * reconstruction passes apply_p_levels' checks.  It stops before the first frame that is anything else, and
 * Python's loop decides that frame (an I plane, or the reference's error).  recon is updated in place.
 *
 * values: the table's int32 fields (frames x 76, C order); mask: its bools (frames x 68); mask_row: the
 * run's mask (68 bytes 0/1); qhigh (column, step, min, max) and qlow (column, step, step >> 1): _PLevels'
 * tables; ahigh (column, multiplier, 0, has bounds, min, max) and alow (column, multiplier, 0): the layout's
 * p_tables; intra_due: the first frame at which the intra period asks for an I plane (frames past the table:
 * never).  Returns (k_stop, skipped, frames, skips, levels, defs, maxima, minima): `skipped` frames are the
 * plane before the run's; per plane of the run its frame and skip count; the planes' levels (viseme,
 * expression, low-level) and 1-bit fields (x[3], x[8], x[9]) as int64 bytes, encode_p_run's compact input,
 * no list per plane; each low-level FAP's bounds over the run (None without planes).  NotImplemented when
 * the arguments are not what this takes (Python's loop then runs).
 */

/* A table of ints from a list, `per` values an entry; -1 with an exception set, 1 if not all ints. */
static int load_table(PyObject *list, int64_t *out, Py_ssize_t entries, Py_ssize_t per) {
    if (!PyList_Check(list) || PyList_GET_SIZE(list) != entries * per) return 1;
    return load_levels(list, out, entries * per);
}

static PyObject *fbacore_plan_p_run(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *values_arg, *mask_arg, *recon_arg, *qhigh_arg, *qlow_arg, *ahigh_arg, *alow_arg;
    Py_buffer mask_row;
    Py_ssize_t k0, nvis, intra_due;
    long long limit;
    int has_vis, has_expr, skip_frames;
    if (!PyArg_ParseTuple(args, "OOny*O!OOLnOOpppn:plan_p_run", &values_arg, &mask_arg, &k0, &mask_row, &PyList_Type,
                          &recon_arg, &qhigh_arg, &qlow_arg, &limit, &nvis, &ahigh_arg, &alow_arg, &has_vis,
                          &has_expr, &skip_frames, &intra_due))
        return NULL;
    PyObject *result = NULL;
    Py_buffer vbuf = {0}, mbuf = {0};
    int have_v = 0, have_m = 0;
    Int64s planes = {NULL, 0, 0}, levels = {NULL, 0, 0}, defs = {NULL, 0, 0}; /* planes: (frame, skip) each */
    if (PyObject_GetBuffer(values_arg, &vbuf, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) goto not_implemented;
    have_v = 1;
    if (PyObject_GetBuffer(mask_arg, &mbuf, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) goto not_implemented;
    have_m = 1;
    /* int32 and bool buffers of the same number of frames (numpy's 'i' / '?'; anything else: Python's loop) */
    if (vbuf.itemsize != 4 || vbuf.format == NULL || strcmp(vbuf.format, "i") != 0 || mbuf.itemsize != 1 ||
        mbuf.format == NULL || strcmp(mbuf.format, "?") != 0 || vbuf.len % (4 * NUM_FIELDS) != 0 ||
        mbuf.len % 68 != 0 || vbuf.len / (4 * NUM_FIELDS) != mbuf.len / 68 || mask_row.len != 68 ||
        PyList_GET_SIZE(recon_arg) != NUM_FIELDS)
        goto not_implemented;
    Py_ssize_t nframes = mbuf.len / 68;
    if (!PyList_Check(qhigh_arg) || !PyList_Check(qlow_arg)) goto not_implemented;
    Py_ssize_t nhigh = PyList_GET_SIZE(qhigh_arg) / 4, nlow = PyList_GET_SIZE(qlow_arg) / 3;
    if (k0 < 0 || k0 > nframes || nhigh > 7 || nvis < 0 || nvis > nhigh || nlow > NUM_FIELDS) goto not_implemented;
    int64_t recon[NUM_FIELDS], qh[4 * 7], ql[3 * NUM_FIELDS], ah[6 * 7], al[3 * NUM_FIELDS];
    int loaded = load_row(recon_arg, recon);
    if (loaded == 0) loaded = load_table(qhigh_arg, qh, nhigh, 4);
    if (loaded == 0) loaded = load_table(qlow_arg, ql, nlow, 3);
    if (loaded == 0) loaded = load_table(ahigh_arg, ah, nhigh, 6);
    if (loaded == 0) loaded = load_table(alow_arg, al, nlow, 3);
    if (loaded < 0) goto done;
    if (loaded > 0) goto not_implemented;
    for (Py_ssize_t i = 0; i < nhigh; i++) /* the two tables describe the same columns, with sane steps */
        if (qh[4 * i] < 0 || qh[4 * i] >= NUM_FIELDS || qh[4 * i + 1] < 0 || qh[4 * i + 1] > (1 << 20) ||
            ah[6 * i] != qh[4 * i] || ah[6 * i + 1] < 0 || ah[6 * i + 1] > (1 << 20) || ah[6 * i + 2] != 0)
            goto not_implemented;
    for (Py_ssize_t i = 0; i < nlow; i++)
        if (ql[3 * i] < 0 || ql[3 * i] >= NUM_FIELDS || ql[3 * i + 1] < 0 || ql[3 * i + 1] > (1 << 20) ||
            ql[3 * i + 2] != ql[3 * i + 1] >> 1 || al[3 * i] != ql[3 * i] || al[3 * i + 1] < 0 ||
            al[3 * i + 1] > (1 << 20) || al[3 * i + 2] != 0)
            goto not_implemented;
    const int32_t *vals = vbuf.buf;
    const unsigned char *masks = mbuf.buf, *row_mask = mask_row.buf;
    Py_ssize_t nsym = nhigh + nlow, k = k0, skipped = 0;
    int64_t top[NUM_FIELDS], bottom[NUM_FIELDS];
    for (; k < nframes; k++) {
        if (memcmp(masks + 68 * k, row_mask, 68) != 0) break; /* a new mask: an I plane */
        const int32_t *x = vals + NUM_FIELDS * k;
        int64_t q[7 + NUM_FIELDS];
        int fits = 1, zero = 1;
        for (Py_ssize_t i = 0; fits && i < nhigh; i++) { /* _PLevels, high-level fields */
            const int64_t *h = qh + 4 * i;
            q[i] = quant_level(x[h[0]] - recon[h[0]], h[1], h[1] >> 1);
            fits = q[i] >= h[2] && q[i] <= h[3];
            zero &= q[i] == 0;
        }
        /* Low-level FAPs, levels and the values they give (apply_p_levels) in one pass: whether a level or a
         * value is out of range is tested once a frame, not a branch a FAP. */
        int64_t next[7 + NUM_FIELDS];
        int outside = 0, broken = 0;
        for (Py_ssize_t i = 0; fits && i < nlow; i++) {
            const int64_t *l = ql + 3 * i;
            int64_t level = quant_level(x[l[0]] - recon[l[0]], l[1], l[2]);
            int64_t value = recon[l[0]] + level * al[3 * i + 1]; /* |level| < 2**41, step <= 2**20: no overflow */
            outside |= (level > limit) | (level < -limit);
            broken |= (value < INT32_MIN_VALUE) | (value > INT32_MAX_VALUE);
            q[nhigh + i] = level;
            next[nhigh + i] = value;
            zero &= level == 0;
        }
        fits &= !outside;
        if (!fits) break; /* a level past its P range: an I plane */
        if (skip_frames && zero && (!has_vis || x[3] == recon[3]) &&
            (!has_expr || (x[8] == recon[8] && x[9] == recon[9]))) { /* _holds: the frame repeats the last */
            if (planes.len) planes.items[planes.len - 1]++;
            else skipped++;
            continue;
        }
        if (k >= intra_due) break; /* the intra period */
        int ok = !broken; /* every value checked before the state changes */
        for (Py_ssize_t i = 0; ok && i < nhigh; i++) {
            const int64_t *h = ah + 6 * i;
            next[i] = recon[h[0]] + q[i] * h[1];
            ok = !h[3] || (next[i] >= h[4] && next[i] <= h[5]);
        }
        if (!ok) break; /* the reference raises its error */
        for (Py_ssize_t i = 0; i < nhigh; i++) recon[ah[6 * i]] = next[i];
        if (has_vis) recon[3] = x[3];
        if (has_expr) {
            recon[8] = x[8];
            recon[9] = x[9];
        }
        int first = planes.len == 0; /* each low-level FAP's bounds over the run, kept as the levels come */
        for (Py_ssize_t i = 0; i < nlow; i++) {
            int64_t v = q[nhigh + i];
            recon[al[3 * i]] = next[nhigh + i];
            top[i] = first || v > top[i] ? v : top[i];
            bottom[i] = first || v < bottom[i] ? v : bottom[i];
        }
        int64_t record[2] = {k, 0}, fields[3] = {x[3], x[8], x[9]};
        if (push_int64s(&planes, record, 2) < 0 || push_int64s(&defs, fields, 3) < 0 ||
            push_int64s(&levels, q, nsym) < 0)
            goto done;
    }
    {
        Py_ssize_t count = planes.len / 2;
        PyObject *parts[6] = {PyList_New(count),
                              PyList_New(count),
                              PyBytes_FromStringAndSize((const char *)levels.items, 8 * levels.len),
                              PyBytes_FromStringAndSize((const char *)defs.items, 8 * defs.len),
                              count ? int64_list(top, nlow) : Py_NewRef(Py_None),
                              count ? int64_list(bottom, nlow) : Py_NewRef(Py_None)};
        int ok = 1;
        for (int j = 0; j < 6; j++) ok &= parts[j] != NULL;
        for (Py_ssize_t i = 0; ok && i < count; i++) {
            PyObject *frame = PyLong_FromLongLong(planes.items[2 * i]);
            PyObject *skip = PyLong_FromLongLong(planes.items[2 * i + 1]);
            if (frame == NULL || skip == NULL) {
                Py_XDECREF(frame);
                Py_XDECREF(skip);
                ok = 0;
                break;
            }
            PyList_SET_ITEM(parts[0], i, frame);
            PyList_SET_ITEM(parts[1], i, skip);
        }
        /* the state after the run, every int made before the list changes */
        PyObject *state[NUM_FIELDS] = {NULL};
        for (Py_ssize_t i = 0; ok && i < NUM_FIELDS; i++) ok = (state[i] = PyLong_FromLongLong(recon[i])) != NULL;
        if (ok) {
            int set = 1; /* a finalizer run by an allocation may have shrunk the list */
            for (Py_ssize_t i = 0; i < NUM_FIELDS; i++)
                if (set) set = PyList_SetItem(recon_arg, i, state[i]) == 0;
                else Py_DECREF(state[i]);
            if (set)
                result = Py_BuildValue("nnNNNNNN", k, skipped, parts[0], parts[1], parts[2], parts[3], parts[4],
                                       parts[5]);
            else
                for (int j = 0; j < 6; j++) Py_XDECREF(parts[j]);
        } else {
            for (Py_ssize_t i = 0; i < NUM_FIELDS; i++) Py_XDECREF(state[i]);
            for (int j = 0; j < 6; j++) Py_XDECREF(parts[j]);
        }
    }
    goto done;
not_implemented:
    PyErr_Clear();
    result = Py_NewRef(Py_NotImplemented);
done:
    PyMem_Free(planes.items);
    PyMem_Free(levels.items);
    PyMem_Free(defs.items);
    if (have_v) PyBuffer_Release(&vbuf);
    if (have_m) PyBuffer_Release(&mbuf);
    PyBuffer_Release(&mask_row);
    return result;
}

/* ---- encode_p_run: the payloads of a run of P planes (encoder._p_payload) ---------------------------------
 *
 * For each plane, the bits _p_payload makes: fba_object_plane_header (is_intra 0, fba_object_mask 01,
 * skip_frames and number_of_frames_to_skip in 4-bit chunks), then decode_pfap's viseme segment and
 * viseme_def, expression segment, init_face and expression_def, and the low-level segment, each segment
 * coded afresh (encode_core) with the run's models (vis, expr, low: their levels minus the range minima
 * vis_min, expr_min, low_min).  It stops before a plane _p_payload would not take or whose segments would
 * raise (a 1-bit field not 0 or 1, a skip past max_frames, levels that are not ints of the models' counts
 * and ranges): Python's path codes that plane, with its errors.  Every plane is checked before its first
 * symbol is coded.  Returns (count, bits, ends, segments): the planes coded, their bits one after another
 * (MSB first, zero-padded to a byte), where each plane ends in them (int64 bytes, a value a plane) and each
 * segment's (start, end, flush slack) in them (int64 bytes, three values a segment, the plane's segments in
 * order): encoder.PackedPlanes, which join_planes reads.  No Python object a plane: a typical VTTS stream
 * has a plane a frame, and making, collecting and freeing their payloads and segment tuples cost more than
 * coding them (session 12).
 */


/* The levels of one segment of a plane as symbols (level - minimum); 1 if they are not ones it codes. */
static int plane_symbols(PyObject *levels, const SegmentModel *models, const int64_t *mins, Py_ssize_t count,
                         int64_t *out) {
    int loaded = load_levels(levels, out, count);
    if (loaded != 0) return loaded;
    for (Py_ssize_t i = 0; i < count; i++) {
        out[i] -= mins[i];
        if (out[i] < 0 || out[i] >= models[i].size) return 1;
    }
    return 0;
}

static PyObject *fbacore_encode_p_run(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *vis_arg, *vis_min_arg, *expr_arg, *expr_min_arg, *low_arg, *low_min_arg;
    PyObject *vis_levels, *expr_levels, *low_levels, *defs_arg, *skips_arg;
    int has_vis, has_expr;
    Py_ssize_t max_frames;
    if (!PyArg_ParseTuple(args, "OOOOOOppOOOOO!n:encode_p_run", &vis_arg, &vis_min_arg, &expr_arg, &expr_min_arg,
                          &low_arg, &low_min_arg, &has_vis, &has_expr, &vis_levels, &expr_levels, &low_levels,
                          &defs_arg, &PyList_Type, &skips_arg, &max_frames))
        return NULL;
    /* The levels as lists per plane (viseme, expression, faps and defs lists), or compact: `vis_levels` one bytes
     * object of int64 levels (viseme, expression, low-level per plane), `expr_levels` and `low_levels` None,
     * `defs` bytes of 3 int64 per plane (the planner's plan_p_run gives them so).  Lists are copied: an
     * allocation below may run a finalizer that changes the caller's; bytes cannot change. */
    int compact = PyBytes_CheckExact(vis_levels);
    if (compact ? (expr_levels != Py_None || low_levels != Py_None || !PyBytes_CheckExact(defs_arg))
                : (!PyList_Check(vis_levels) || !PyList_Check(expr_levels) || !PyList_Check(low_levels) ||
                   !PyList_Check(defs_arg))) {
        PyErr_SetString(PyExc_TypeError, "encode_p_run: levels as four lists, or as bytes, None, None and bytes");
        return NULL;
    }
    PyObject *lists[5];
    if (compact) {
        PyObject *given[5] = {vis_levels, expr_levels, low_levels, defs_arg, NULL};
        for (int i = 0; i < 4; i++) lists[i] = Py_NewRef(given[i]);
        lists[4] = PyList_GetSlice(skips_arg, 0, PY_SSIZE_T_MAX);
    } else {
        PyObject *given[5] = {vis_levels, expr_levels, low_levels, defs_arg, skips_arg};
        for (int i = 0; i < 5; i++) lists[i] = PyList_GetSlice(given[i], 0, PY_SSIZE_T_MAX);
    }
    for (int i = 0; i < 5; i++)
        if (lists[i] == NULL) {
            for (int j = 0; j < 5; j++) Py_XDECREF(lists[j]);
            return NULL;
        }
    vis_levels = lists[0], expr_levels = lists[1], low_levels = lists[2], defs_arg = lists[3], skips_arg = lists[4];
    PyObject *result = NULL;
    PlaneModels pm = {{NULL, NULL, NULL}, {NULL, NULL, NULL}, {0, 0, 0}};
    Int64s ends = {NULL, 0, 0}, segs = {NULL, 0, 0};
    SegmentModel *vis = NULL, *expr = NULL, *low = NULL;
    Py_ssize_t nvis = 0, nexpr = 0, nlow = 0;
    int64_t *mins = NULL, *symbols = NULL, *sizes = NULL;
    BitSink w = {NULL, 0, 0, 0, 0};
    Py_ssize_t nplanes = PyList_GET_SIZE(skips_arg);
    if (!compact && (PyList_GET_SIZE(vis_levels) != nplanes || PyList_GET_SIZE(expr_levels) != nplanes ||
                     PyList_GET_SIZE(low_levels) != nplanes || PyList_GET_SIZE(defs_arg) != nplanes)) {
        PyErr_SetString(UsageError_cls, "encode_p_run: the planes' lists differ in length");
        goto done;
    }
    if (plane_models_open(&pm, vis_arg, expr_arg, low_arg) < 0) goto done;
    vis = pm.models[0], expr = pm.models[1], low = pm.models[2];
    nvis = pm.count[0], nexpr = pm.count[1], nlow = pm.count[2];
    Py_ssize_t nsym = nvis + nexpr + nlow;
    if (compact && (PyBytes_GET_SIZE(vis_levels) != nplanes * nsym * 8 || PyBytes_GET_SIZE(defs_arg) != nplanes * 24 ||
                    (!has_vis && nvis) || (!has_expr && nexpr))) {
        PyErr_SetString(UsageError_cls, "encode_p_run: the levels' bytes do not match the planes and models");
        goto done;
    }
    mins = PyMem_New(int64_t, nsym + 1);
    symbols = PyMem_New(int64_t, nsym + 1);
    sizes = PyMem_New(int64_t, nsym + 1);
    if (mins == NULL || symbols == NULL || sizes == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t i = 0; i < nsym; i++)
        sizes[i] = (i < nvis ? vis[i] : i < nvis + nexpr ? expr[i - nvis] : low[i - nvis - nexpr]).size;
    if (load_int64s(vis_min_arg, mins, nvis, "viseme minima") < 0 ||
        load_int64s(expr_min_arg, mins + nvis, nexpr, "expression minima") < 0 ||
        load_int64s(low_min_arg, mins + nvis + nexpr, nlow, "low-level minima") < 0)
        goto done;
    for (Py_ssize_t i = 0; i < nsym; i++)
        if (mins[i] <= -LEVEL_VALUE_LIMIT || mins[i] >= LEVEL_VALUE_LIMIT) {
            PyErr_SetString(UsageError_cls, "encode_p_run: a range minimum past 2**40");
            goto done;
        }
    if (sink_open(&w) < 0) goto done;
    Py_ssize_t count = 0;
    for (; count < nplanes; count++) {
        /* the plane's fields, all checked before its first symbol is coded */
        int64_t defs[3] = {0, 0, 0}, skip = 0;
        int loaded = 0, overflow;
        PyObject *skip_item = PyList_GET_ITEM(skips_arg, count);
        if (!PyLong_CheckExact(skip_item)) loaded = 1;
        if (compact) {
            memcpy(defs, PyBytes_AS_STRING(defs_arg) + 24 * count, 24);
            for (int i = 0; i < 3; i++)
                if (defs[i] != 0 && defs[i] != 1) loaded = 1;
        } else {
            PyObject *d = PyList_GET_ITEM(defs_arg, count);
            if (!PyTuple_CheckExact(d) || PyTuple_GET_SIZE(d) != 3) loaded = 1;
            for (int i = 0; loaded == 0 && i < 3; i++) { /* 0 or 1 (False and True too, as in _p_payload) */
                PyObject *item = PyTuple_GET_ITEM(d, i);
                if (!PyLong_Check(item)) loaded = 1;
                else if ((defs[i] = PyLong_AsLongLongAndOverflow(item, &overflow)) == -1 && PyErr_Occurred())
                    loaded = -1;
                else if (overflow || (defs[i] != 0 && defs[i] != 1)) loaded = 1;
            }
        }
        if (loaded == 0) {
            if ((skip = PyLong_AsLongLongAndOverflow(skip_item, &overflow)) == -1 && PyErr_Occurred()) loaded = -1;
            else if (overflow || skip < 0 || skip > max_frames) loaded = 1;
        }
        if (loaded == 0 && compact) { /* the row's levels as symbols, each within its model */
            const char *row = PyBytes_AS_STRING(vis_levels) + 8 * nsym * count;
            memcpy(symbols, row, 8 * (size_t)nsym);
            int outside = 0; /* one test for the row, no branch per symbol */
            for (Py_ssize_t i = 0; i < nsym; i++) {
                int wild = symbols[i] <= -LEVEL_VALUE_LIMIT || symbols[i] >= LEVEL_VALUE_LIMIT; /* any int64 */
                symbols[i] = wild ? 0 : symbols[i] - mins[i]; /* |level|, |min| < 2**40: no overflow */
                outside |= wild | (symbols[i] < 0) | (symbols[i] >= sizes[i]);
            }
            loaded = outside;
        } else {
            if (loaded == 0 && has_vis)
                loaded = plane_symbols(PyList_GET_ITEM(vis_levels, count), vis, mins, nvis, symbols);
            if (loaded == 0 && has_expr)
                loaded = plane_symbols(PyList_GET_ITEM(expr_levels, count), expr, mins + nvis, nexpr, symbols + nvis);
            if (loaded == 0)
                loaded = plane_symbols(PyList_GET_ITEM(low_levels, count), low, mins + nvis + nexpr, nlow,
                                       symbols + nvis + nexpr);
        }
        if (loaded < 0) goto done;
        if (loaded > 0) break; /* Python's path codes this plane */
        /* fba_object_plane_header: is_intra 0, fba_object_mask 01, skip_frames, the skip in 4-bit chunks */
        if (put_field(&w, 2 | (skip > 0), 4) < 0) goto done;
        for (int64_t left = skip; skip > 0;) { /* chunks of 15 go on; the last is below 15 (maybe 0) */
            int64_t chunk = left < 15 ? left : 15;
            if (put_field(&w, (uint64_t)chunk, 4) < 0) goto done;
            left -= chunk;
            if (chunk != 15) break;
        }
        struct {
            int on;
            const SegmentModel *models;
            Py_ssize_t count;
            const int64_t *symbols;
        } parts[3] = {{has_vis, vis, nvis, symbols},
                      {has_expr, expr, nexpr, symbols + nvis},
                      {1, low, nlow, symbols + nvis + nexpr}};
        for (int part = 0; part < 3; part++) {
            if (!parts[part].on) continue;
            int64_t seg[3] = {w.nbits, 0, 0};
            if (encode_core(&w, parts[part].models, parts[part].count, parts[part].symbols, &seg[2]) < 0) goto done;
            seg[1] = w.nbits;
            if (push_int64s(&segs, seg, 3) < 0) goto done;
            if (part == 0 && put_raw(&w, (int)defs[0]) < 0) goto done; /* viseme_def */
            if (part == 1 && (put_raw(&w, (int)defs[1]) < 0 || put_raw(&w, (int)defs[2]) < 0)) goto done;
        }
        int64_t end = w.nbits;
        if (push_int64s(&ends, &end, 1) < 0) goto done;
    }
    {
        PyObject *bits = PyBytes_FromStringAndSize((const char *)w.buf, (w.nbits + 7) >> 3);
        PyObject *ends_out = bits ? int64_bytes(&ends) : NULL, *segs_out = ends_out ? int64_bytes(&segs) : NULL;
        if (segs_out != NULL) result = Py_BuildValue("nOOO", count, bits, ends_out, segs_out);
        Py_XDECREF(bits);
        Py_XDECREF(ends_out);
        Py_XDECREF(segs_out);
    }
done:
    for (int i = 0; i < 5; i++) Py_DECREF(lists[i]);
    PyMem_Free(w.buf);
    PyMem_Free(mins);
    PyMem_Free(symbols);
    PyMem_Free(sizes);
    PyMem_Free(ends.items);
    PyMem_Free(segs.items);
    plane_models_close(&pm);
    return result;
}

/* ---- level_bounds: the largest and smallest level of each FAP over a run's P planes (encoder._range_codes) --
 *
 * rows: per plane its low-level levels (lists of `width` ints).  Returns (maxima, minima), or NotImplemented
 * for anything else (no rows, a row of another length, a value that is not an int of 64 bits): Python's
 * zip(*rows) then runs.
 */

static PyObject *fbacore_level_bounds(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *rows;
    Py_ssize_t width;
    if (!PyArg_ParseTuple(args, "O!n:level_bounds", &PyList_Type, &rows, &width)) return NULL;
    Py_ssize_t count = PyList_GET_SIZE(rows);
    if (count == 0 || width < 0 || width > NUM_FIELDS) Py_RETURN_NOTIMPLEMENTED;
    int64_t top[NUM_FIELDS], bottom[NUM_FIELDS];
    for (Py_ssize_t i = 0; i < count; i++) {
        PyObject *row = PyList_GET_ITEM(rows, i);
        if (!PyList_Check(row) || PyList_GET_SIZE(row) != width) Py_RETURN_NOTIMPLEMENTED;
        for (Py_ssize_t j = 0; j < width; j++) {
            PyObject *item = PyList_GET_ITEM(row, j);
            int overflow;
            if (!PyLong_CheckExact(item)) Py_RETURN_NOTIMPLEMENTED;
            long long v = PyLong_AsLongLongAndOverflow(item, &overflow);
            if (v == -1 && PyErr_Occurred()) return NULL;
            if (overflow) Py_RETURN_NOTIMPLEMENTED;
            if (i == 0 || v > top[j]) top[j] = v;
            if (i == 0 || v < bottom[j]) bottom[j] = v;
        }
    }
    PyObject *maxima = int64_list(top, width), *minima = maxima ? int64_list(bottom, width) : NULL;
    if (minima == NULL) {
        Py_XDECREF(maxima);
        return NULL;
    }
    return Py_BuildValue("NN", maxima, minima);
}

/* ---- range_codes: an I plane's range codes, from the levels they must hold (encoder._range_codes) ----------
 *
 * faps: the I plane's low-level levels; highs, lows: each FAP's largest and smallest P-plane level over the
 * planes the codes govern; fap_quant 0..31; defaults: None, or per FAP the 4 codes of DEFAULT_RANGE_CODES
 * that each code is at least (ranges="default").  Per FAP (i_max, i_min, p_max, p_min): the smallest 5-bit
 * code whose range (code * RANGE_DELTA / fap_quant, [VD] decode_new_minmax) reaches the magnitude the slot
 * must hold (quant.codes_for_ranges).  NotImplemented for anything else, a level past 2**40 or one that no
 * code reaches: Python's path runs (and raises its ValueError).
 */
#define RANGE_DELTA 60
#define MAX_RANGE_CODE 31

static PyObject *fbacore_range_codes(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *faps_arg, *highs_arg, *lows_arg, *defaults_arg;
    Py_ssize_t fap_quant;
    if (!PyArg_ParseTuple(args, "OOOnO:range_codes", &faps_arg, &highs_arg, &lows_arg, &fap_quant, &defaults_arg))
        return NULL;
    if (!PyList_CheckExact(faps_arg) || fap_quant < 0 || fap_quant > 31) Py_RETURN_NOTIMPLEMENTED;
    Py_ssize_t width = PyList_GET_SIZE(faps_arg);
    if (width > NUM_FIELDS || (defaults_arg != Py_None && (!PyList_CheckExact(defaults_arg) ||
                                                           PyList_GET_SIZE(defaults_arg) != width)))
        Py_RETURN_NOTIMPLEMENTED;
    int64_t levels[3][NUM_FIELDS], floor_codes[NUM_FIELDS][4] = {{0}};
    PyObject *given[3] = {faps_arg, highs_arg, lows_arg};
    for (int g = 0; g < 3; g++) {
        int loaded = small_ints(given[g], levels[g], width, -LEVEL_VALUE_LIMIT, LEVEL_VALUE_LIMIT);
        if (loaded < 0) return NULL;
        if (loaded > 0) Py_RETURN_NOTIMPLEMENTED;
    }
    for (Py_ssize_t j = 0; defaults_arg != Py_None && j < width; j++) {
        int loaded = small_ints(PyList_GET_ITEM(defaults_arg, j), floor_codes[j], 4, 0, MAX_RANGE_CODE);
        if (loaded < 0) return NULL;
        if (loaded > 0) Py_RETURN_NOTIMPLEMENTED;
    }
    int64_t divisor = fap_quant ? fap_quant : 1; /* [VD] scaler: fap_quant = 0 divides by 1 */
    PyObject *out = PyList_New(width);
    if (out == NULL) return NULL;
    for (Py_ssize_t j = 0; j < width; j++) {
        int64_t f = levels[0][j], h = levels[1][j], l = levels[2][j];
        int64_t needed[4] = {f > 0 ? f : 0, f < 0 ? -f : 0, h > 0 ? h : 0, l < 0 ? -l : 0};
        int64_t codes[4];
        for (int slot = 0; slot < 4; slot++) {
            int64_t code = (needed[slot] * divisor + RANGE_DELTA - 1) / RANGE_DELTA; /* ceil: code_for_range */
            if (code > MAX_RANGE_CODE) {
                Py_DECREF(out);
                Py_RETURN_NOTIMPLEMENTED;
            }
            codes[slot] = code > floor_codes[j][slot] ? code : floor_codes[j][slot];
        }
        PyObject *item = Py_BuildValue("(LLLL)", (long long)codes[0], (long long)codes[1], (long long)codes[2],
                                       (long long)codes[3]);
        if (item == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, j, item);
    }
    return out;
}

/* ---- join_planes: the planes one after another (encoder._assemble's loop) ----------------------------------
 *
 * payloads: per plane (value, nbits), its bits MSB first, or for a run of planes an encoder.PackedPlanes
 * (encode_p_run's bits, ends and segments); starts: per plane (a run counts its planes) whether it is
 * preceded by next_start_code() stuffing (a '0', then '1's to the byte boundary) and
 * fba_object_plane_start_code; segments: per payload its segments (start, end, flush slack) from the
 * payload's first bit (None for a PackedPlanes, which holds its own), or None for no spans.  base: where the
 * first plane goes, a multiple of 8.  Returns (data, nbits, boundaries, spans): the bits (zero-padded to a
 * byte), their count, where each plane starts (a list) and where each segment is (int64 bytes, three values
 * a segment), from base's origin; NotImplemented when an argument is not what this takes (a value that does
 * not fit its bits, a non-int, a PackedPlanes whose parts disagree): Python's loop runs.
 */

/* Unsigned `value` as `nbytes` big-endian bytes; 1 if it is negative or needs more, -1 on an error. */
static int long_to_be_bytes(PyObject *value, unsigned char *out, Py_ssize_t nbytes) {
#if PY_VERSION_HEX >= 0x030D0000
    Py_ssize_t need = PyLong_AsNativeBytes(value, out, nbytes, Py_ASNATIVEBYTES_BIG_ENDIAN |
                                                                  Py_ASNATIVEBYTES_UNSIGNED_BUFFER |
                                                                  Py_ASNATIVEBYTES_REJECT_NEGATIVE);
    if (need < 0) {
        if (!PyErr_ExceptionMatches(PyExc_ValueError)) return -1;
        PyErr_Clear();
        return 1;
    }
    return need > nbytes ? 1 : 0;
#else
    /* unsigned: a negative value or one of more bytes raises OverflowError */
    if (_PyLong_AsByteArray((PyLongObject *)value, out, (size_t)nbytes, 0, 0) < 0) {
        if (!PyErr_ExceptionMatches(PyExc_OverflowError)) return -1;
        PyErr_Clear();
        return 1;
    }
    return 0;
#endif
}

/* Bits [from, to) of src (`nbytes` long; no byte past it is read) appended, 56 at a time. */
static int put_copied_bits(BitSink *w, const unsigned char *src, Py_ssize_t nbytes, Py_ssize_t from, Py_ssize_t to) {
    if (to > from && sink_room(w, to - from) < 0) return -1; /* bits of bytes objects: no overflow */
    while (from < to) { /* 56 bits a step: one load from the source, one load and store in the sink */
        int take = to - from < 56 ? (int)(to - from) : 56;
        Py_ssize_t byte = from >> 3;
        uint64_t word = 0;
        if (byte + 8 <= nbytes) word = load_be64(src + byte);
        else
            for (int i = 0; i < 8; i++) word = (word << 8) | (byte + i < nbytes ? src[byte + i] : 0);
        or_bits(w, (word << (from & 7)) >> (64 - take), take); /* take <= 56: the shift stays below 64 */
        from += take;
    }
    return 0;
}

/* A segment's (start, end, slack) read from a Python triple into field[3]; 0 if it is not three ints of 50
 * bits (start and end). */
static int segment_fields(PyObject *seg, long long *field) {
    if (!PyTuple_Check(seg) || PyTuple_GET_SIZE(seg) != 3) return 0;
    for (int k = 0; k < 3; k++) {
        int overflow = 0;
        PyObject *item = PyTuple_GET_ITEM(seg, k);
        if (!PyLong_CheckExact(item)) return 0;
        field[k] = PyLong_AsLongLongAndOverflow(item, &overflow);
        if (overflow || (field[k] == -1 && PyErr_Occurred())) {
            PyErr_Clear();
            return 0;
        }
    }
    return field[0] >= -((long long)1 << 50) && field[0] <= ((long long)1 << 50) &&
           field[1] >= -((long long)1 << 50) && field[1] <= ((long long)1 << 50);
}

/* An encoder.PackedPlanes' three bytes attributes, new references; 0 (no error set) if it has no such parts
 * or they disagree: ends a multiple of 8 bytes and ascending within bits, segments the same number a plane,
 * each within its plane. */
static int packed_parts(PyObject *item, PyObject **bits, PyObject **ends, PyObject **segs) {
    *bits = PyObject_GetAttrString(item, "bits");
    *ends = *bits ? PyObject_GetAttrString(item, "ends") : NULL;
    *segs = *ends ? PyObject_GetAttrString(item, "segments") : NULL;
    if (*segs == NULL) {
        if (!PyErr_ExceptionMatches(PyExc_AttributeError)) return -1;
        PyErr_Clear();
    } else if (PyBytes_CheckExact(*bits) && PyBytes_CheckExact(*ends) && PyBytes_CheckExact(*segs) &&
               PyBytes_GET_SIZE(*ends) % 8 == 0 && PyBytes_GET_SIZE(*segs) % 24 == 0) {
        Py_ssize_t count = PyBytes_GET_SIZE(*ends) / 8, nsegs = PyBytes_GET_SIZE(*segs) / 24;
        Py_ssize_t per = count ? nsegs / count : 0, limit = 8 * PyBytes_GET_SIZE(*bits);
        int ok = count ? per * count == nsegs : nsegs == 0;
        for (Py_ssize_t i = 0; ok && i < count; i++) {
            int64_t from = i ? int64_at(*ends, i - 1) : 0, to = int64_at(*ends, i);
            ok = from <= to && to <= limit;
            for (Py_ssize_t j = 0; ok && j < per; j++) {
                Py_ssize_t k = 3 * (i * per + j);
                int64_t start = int64_at(*segs, k), end = int64_at(*segs, k + 1);
                ok = from <= start && start <= end && end <= to;
            }
        }
        if (ok) return 1;
    }
    Py_XDECREF(*bits);
    Py_XDECREF(*ends);
    Py_XDECREF(*segs);
    *bits = *ends = *segs = NULL;
    return 0;
}

static PyObject *fbacore_join_planes(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *payloads, *starts, *segments;
    Py_ssize_t base;
    if (!PyArg_ParseTuple(args, "O!O!On:join_planes", &PyList_Type, &payloads, &PyList_Type, &starts, &segments,
                          &base))
        return NULL;
    Py_ssize_t count = PyList_GET_SIZE(payloads), nplanes = PyList_GET_SIZE(starts);
    if (base < 0 || base > ((Py_ssize_t)1 << 50) || base % 8 != 0 ||
        (segments != Py_None && (!PyList_Check(segments) || PyList_GET_SIZE(segments) != count)))
        Py_RETURN_NOTIMPLEMENTED;
    /* Private copies (the tuples and lists in them referenced): an allocation below may run a finalizer. */
    PyObject *own[3] = {PyList_GetSlice(payloads, 0, count), PyList_GetSlice(starts, 0, nplanes),
                        segments == Py_None ? Py_NewRef(Py_None) : PyList_GetSlice(segments, 0, count)};
    if (own[0] == NULL || own[1] == NULL || own[2] == NULL) {
        for (int i = 0; i < 3; i++) Py_XDECREF(own[i]);
        return NULL;
    }
    payloads = own[0], starts = own[1], segments = own[2];
    PyObject *result = NULL, *boundaries = PyList_New(0), *bits = NULL, *ends = NULL, *segs = NULL;
    BitSink w = {NULL, 0, 0, 0, 0};
    Int64s spans = {NULL, 0, 0};
    unsigned char *bytes = NULL;
    Py_ssize_t bytes_cap = 0, plane = 0; /* plane: the index in starts of the next plane */
    int skip_rest = 0; /* NotImplemented */
    if (boundaries == NULL || sink_open(&w) < 0) goto done;
    for (Py_ssize_t i = 0; i < count && !skip_rest; i++) {
        PyObject *payload = PyList_GET_ITEM(payloads, i);
        int packed = !PyTuple_Check(payload);
        Py_ssize_t planes = 1;
        if (packed) {
            int got = packed_parts(payload, &bits, &ends, &segs);
            if (got < 0) goto done;
            if (got == 0 || (segments != Py_None && PyList_GET_ITEM(segments, i) != Py_None)) {
                skip_rest = 1;
                break;
            }
            planes = PyBytes_GET_SIZE(ends) / 8;
        }
        if (planes > nplanes - plane) {
            skip_rest = 1;
            break;
        }
        Py_ssize_t per = packed && planes ? PyBytes_GET_SIZE(segs) / 24 / planes : 0;
        for (Py_ssize_t j = 0; j < planes; j++, plane++) {
            PyObject *start = PyList_GET_ITEM(starts, plane);
            PyObject *b = PyLong_FromSsize_t(base + w.nbits);
            if (b == NULL || PyList_Append(boundaries, b) < 0) {
                Py_XDECREF(b);
                goto done;
            }
            Py_DECREF(b);
            if (start == Py_True) {
                int stuffing = 8 - (int)(w.nbits & 7);
                if (put_raw_bits(&w, (1u << (stuffing - 1)) - 1, stuffing) < 0 ||
                    put_raw_bits(&w, PLANE_START_CODE, 32) < 0)
                    goto done;
            } else if (start != Py_False) {
                skip_rest = 1;
                break;
            }
            if (packed) { /* the plane's bits and segments, moved to where it now starts */
                int64_t from = j ? int64_at(ends, j - 1) : 0, shift = base + w.nbits - from;
                for (Py_ssize_t k = 0; segments != Py_None && k < per; k++) {
                    Py_ssize_t at = 3 * (j * per + k);
                    int64_t span[3] = {int64_at(segs, at) + shift, int64_at(segs, at + 1) + shift, int64_at(segs, at + 2)};
                    if (push_int64s(&spans, span, 3) < 0) goto done;
                }
                if (put_copied_bits(&w, (const unsigned char *)PyBytes_AS_STRING(bits), PyBytes_GET_SIZE(bits), from,
                                    int64_at(ends, j)) < 0)
                    goto done;
            }
        }
        Py_CLEAR(bits);
        Py_CLEAR(ends);
        Py_CLEAR(segs);
        if (packed || skip_rest) continue;
        if (segments != Py_None) {
            PyObject *plane_segs = PyList_GET_ITEM(segments, i); /* a list or a tuple of triples */
            if (!PyList_Check(plane_segs) && !PyTuple_Check(plane_segs)) {
                skip_rest = 1;
                break;
            }
            for (Py_ssize_t k = 0; k < PySequence_Fast_GET_SIZE(plane_segs); k++) {
                long long field[3];
                if (!segment_fields(PySequence_Fast_GET_ITEM(plane_segs, k), field)) {
                    skip_rest = 1;
                    break;
                }
                int64_t span[3] = {base + w.nbits + field[0], base + w.nbits + field[1], field[2]};
                if (push_int64s(&spans, span, 3) < 0) goto done;
            }
            if (skip_rest) break;
        }
        Py_ssize_t nbits;
        PyObject *value;
        if (PyTuple_GET_SIZE(payload) != 2 || !PyLong_CheckExact(value = PyTuple_GET_ITEM(payload, 0)) ||
            !PyLong_CheckExact(PyTuple_GET_ITEM(payload, 1)) ||
            (nbits = PyLong_AsSsize_t(PyTuple_GET_ITEM(payload, 1))) < 0 || nbits > ((Py_ssize_t)1 << 40)) {
            PyErr_Clear();
            skip_rest = 1;
            break;
        }
        if (nbits <= 64) { /* most planes a Python path codes: the value in one machine word */
            unsigned long long v = PyLong_AsUnsignedLongLong(value);
            if (v == (unsigned long long)-1 && PyErr_Occurred()) {
                PyErr_Clear(); /* negative or too wide: the bytes below say which */
            } else if (nbits < 64 && (v >> nbits) != 0) {
                skip_rest = 1;
                break;
            } else {
                if (nbits > 32 && put_raw_bits(&w, (uint32_t)(v >> 32), (int)(nbits - 32)) < 0) goto done;
                if (put_raw_bits(&w, (uint32_t)v, nbits > 32 ? 32 : (int)nbits) < 0) goto done;
                continue;
            }
        }
        Py_ssize_t nbytes = (nbits + 7) >> 3;
        if (nbytes + 1 > bytes_cap) {
            PyMem_Free(bytes);
            bytes_cap = 2 * nbytes + 16;
            if ((bytes = PyMem_Malloc(bytes_cap)) == NULL) {
                PyErr_NoMemory();
                goto done;
            }
        }
        /* the value as (nbits + pad) bits, its last pad bits 0: must be below 2**nbits */
        int fits = long_to_be_bytes(value, bytes + 1, nbytes);
        if (fits < 0) goto done;
        int pad = (int)(nbytes * 8 - nbits);
        if (fits > 0 || (nbytes && pad && (bytes[1] >> (8 - pad)) != 0)) {
            skip_rest = 1;
            break;
        }
        /* the value is right-aligned in its bytes: its bits are pad.. of bytes + 1 */
        if (put_copied_bits(&w, bytes + 1, nbytes, pad, pad + nbits) < 0) goto done;
    }
    if (skip_rest || plane != nplanes) {
        result = Py_NewRef(Py_NotImplemented);
        goto done;
    }
    {
        PyObject *data = PyBytes_FromStringAndSize((const char *)w.buf, (w.nbits + 7) >> 3);
        PyObject *spans_out = data ? int64_bytes(&spans) : NULL;
        if (spans_out != NULL) result = Py_BuildValue("OnOO", data, w.nbits, boundaries, spans_out);
        Py_XDECREF(data);
        Py_XDECREF(spans_out);
    }
done:
    for (int i = 0; i < 3; i++) Py_DECREF(own[i]);
    Py_XDECREF(bits);
    Py_XDECREF(ends);
    Py_XDECREF(segs);
    PyMem_Free(bytes);
    PyMem_Free(w.buf);
    PyMem_Free(spans.items);
    Py_XDECREF(boundaries);
    return result;
}

/* ---- zero_tails: the segments that end in a run of zeros (encoder._legacy_safe's screen) -------------------
 *
 * The indices of the spans (join_planes' int64 triples (start, end, slack)) of `data` whose last `count` bits,
 * all within the segment and the data, are 0: the only ones legacy.legacy_stop can report (it needs at least
 * MIN_ZEROS zeros at the end).  NotImplemented for anything else (spans not whole triples, `count` outside
 * 1..64, a bit offset past 2**62).
 */

static PyObject *fbacore_zero_tails(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer data, spans;
    int count;
    if (!PyArg_ParseTuple(args, "y*y*i:zero_tails", &data, &spans, &count)) return NULL;
    PyObject *out = NULL;
    if (count < 1 || count > 64 || spans.len % 24 != 0) goto not_implemented;
    /* y*: a C-contiguous buffer (bytes, array('q')), its int64s read by load_int64 */
    Py_ssize_t nspans = spans.len / 24;
    for (Py_ssize_t i = 0; i < 3 * nspans; i++) {
        int64_t v = load_int64(spans.buf, i);
        if (i % 3 != 2 && (v < -(INT64_C(1) << 62) || v > (INT64_C(1) << 62))) goto not_implemented;
    }
    out = PyList_New(0);
    if (out == NULL) goto done;
    const unsigned char *bytes = data.buf;
    int64_t nbits = (int64_t)data.len * 8;
    for (Py_ssize_t i = 0; i < nspans; i++) {
        int64_t start = load_int64(spans.buf, 3 * i), end = load_int64(spans.buf, 3 * i + 1);
        if (start > end - count) continue; /* end - start < count, without overflow (both within 2**62) */
        int zero = 1; /* bits outside the data read as 0, as legacy.peek_bits reads them */
        for (int64_t bit = end - count; zero && bit < end; bit++)
            zero = bit < 0 || bit >= nbits || !((bytes[bit >> 3] >> (7 - (bit & 7))) & 1);
        if (!zero) continue;
        PyObject *index = PyLong_FromSsize_t(i);
        if (index == NULL || PyList_Append(out, index) < 0) {
            Py_XDECREF(index);
            Py_CLEAR(out);
            goto done;
        }
        Py_DECREF(index);
    }
    goto done;
not_implemented:
    out = Py_NewRef(Py_NotImplemented);
done:
    PyBuffer_Release(&data);
    PyBuffer_Release(&spans);
    return out;
}

/* ---- frames_from_rows: the decoder's per-plane states on the frame grid (planes.frames_from_planes) --------
 *
 * Per plane, in order: its state (clamped to 0..63 in the `clamped` columns), the left/right copy of an
 * unsent FAP from its sent partner ([VF] interpolateLR), then "hold" (a FAP not sent keeps the value of the
 * last plane that sent it; never sent: absent) or "drop" (exactly what the plane sends); fields of absent
 * FAPs are 0; the row is written once for every frame the plane covers.  The tables are planes.py's
 * (cited there): each field's FAP, the LR pairs' FAP and field indices, the clamped columns.  Returns
 * (mask bytes, frames x 68 of 0/1; values bytes, frames x 76 native int32), or NotImplemented when the rows
 * are not what this function takes (a mask that is not a tuple of 68, more than max_frames frames, a value
 * past int32): planes.py's numpy path then runs, and raises what it raises.
 */

#define NUM_FAPS 68

static PyObject *fbacore_frames_from_rows(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer vbuf, fbuf, lbuf, cbuf;
    PyObject *masks_arg, *counts_arg, *result = NULL, *mask_out = NULL, *value_out = NULL;
    int hold, lr_copy, clamp;
    Py_ssize_t max_frames;
    if (!PyArg_ParseTuple(args, "y*O!O!y*y*y*pppn:frames_from_rows", &vbuf, &PyList_Type, &masks_arg,
                          &PyList_Type, &counts_arg, &fbuf, &lbuf, &cbuf, &hold, &lr_copy, &clamp, &max_frames))
        return NULL;
    /* Private copies of the lists: the finalizer of an object freed by a later allocation cannot change them
     * (the values' buffer is held by vbuf: its exporter cannot resize it meanwhile). */
    PyObject *masks = PyList_GetSlice(masks_arg, 0, PY_SSIZE_T_MAX);
    PyObject *counts = PyList_GetSlice(counts_arg, 0, PY_SSIZE_T_MAX);
    if (masks == NULL || counts == NULL) goto done;
    const unsigned char *field_fap = fbuf.buf, *lr = lbuf.buf, *clamped = cbuf.buf;
    Py_ssize_t planes = PyList_GET_SIZE(masks), nlr = lbuf.len / 4;
    int tables_ok = fbuf.len == NUM_FIELDS && lbuf.len % 4 == 0 && cbuf.len <= NUM_FIELDS;
    for (Py_ssize_t i = 0; tables_ok && i < NUM_FIELDS; i++) tables_ok = field_fap[i] < NUM_FAPS;
    for (Py_ssize_t i = 0; tables_ok && i < nlr; i++)
        tables_ok = lr[4 * i] < NUM_FAPS && lr[4 * i + 1] < NUM_FAPS && lr[4 * i + 2] < NUM_FIELDS &&
                    lr[4 * i + 3] < NUM_FIELDS;
    for (Py_ssize_t i = 0; tables_ok && i < cbuf.len; i++) tables_ok = clamped[i] < NUM_FIELDS;
    if (!tables_ok) {
        PyErr_SetString(UsageError_cls, "frames_from_rows: bad tables");
        goto done;
    }
    if (PyList_GET_SIZE(counts) != planes || planes > PY_SSIZE_T_MAX / (8 * NUM_FIELDS) ||
        vbuf.len != planes * 8 * NUM_FIELDS || max_frames < 0) {
        PyErr_SetString(UsageError_cls, "frames_from_rows: the rows' lengths differ");
        goto done;
    }
    Py_ssize_t total = 0;
    for (Py_ssize_t p = 0; p < planes; p++) {
        PyObject *item = PyList_GET_ITEM(counts, p);
        Py_ssize_t count = PyLong_CheckExact(item) ? PyLong_AsSsize_t(item) : -1;
        if (count == -1 && PyErr_Occurred()) PyErr_Clear();
        if (count < 0 || count > max_frames - total) goto not_implemented;
        total += count;
    }
    mask_out = PyBytes_FromStringAndSize(NULL, total * NUM_FAPS);
    value_out = PyBytes_FromStringAndSize(NULL, total * NUM_FIELDS * (Py_ssize_t)sizeof(int32_t));
    if (mask_out == NULL || value_out == NULL) goto done;
    unsigned char *mask_at = (unsigned char *)PyBytes_AS_STRING(mask_out);
    int32_t row[NUM_FIELDS];
    char *value_at = PyBytes_AS_STRING(value_out);
    unsigned char sent[NUM_FAPS] = {0}, got[NUM_FAPS], ever[NUM_FAPS] = {0};
    int64_t last[NUM_FIELDS] = {0}, v[NUM_FIELDS];
    PyObject *previous = NULL; /* the mask tuple `sent` was read from: a run of planes shares one */
    for (Py_ssize_t p = 0; p < planes; p++) {
        PyObject *mask = PyList_GET_ITEM(masks, p);
        if (mask != previous) {
            if (!PyTuple_CheckExact(mask) || PyTuple_GET_SIZE(mask) != NUM_FAPS) goto not_implemented;
            for (int f = 0; f < NUM_FAPS; f++) {
                PyObject *bit = PyTuple_GET_ITEM(mask, f);
                if (bit != Py_True && bit != Py_False) goto not_implemented;
                sent[f] = bit == Py_True;
            }
            previous = mask;
        }
        memcpy(v, (const char *)vbuf.buf + p * 8 * NUM_FIELDS, sizeof v);
        if (clamp)
            for (Py_ssize_t i = 0; i < cbuf.len; i++) {
                int64_t *x = &v[clamped[i]];
                *x = *x < 0 ? 0 : *x > 63 ? 63 : *x;
            }
        memcpy(got, sent, sizeof got);
        if (lr_copy) /* the pairs are disjoint, and each looks at what the plane sent */
            for (Py_ssize_t i = 0; i < nlr; i++) {
                const unsigned char *pair = lr + 4 * i; /* left FAP, right FAP, their fields */
                if (sent[pair[0]] && !sent[pair[1]]) {
                    v[pair[3]] = v[pair[2]];
                    got[pair[1]] = 1;
                } else if (sent[pair[1]] && !sent[pair[0]]) {
                    v[pair[2]] = v[pair[3]];
                    got[pair[0]] = 1;
                }
            }
        const unsigned char *present = got;
        if (hold) {
            for (int f = 0; f < NUM_FAPS; f++) ever[f] |= got[f];
            present = ever;
        }
        for (int c = 0; c < NUM_FIELDS; c++) {
            int f = field_fap[c];
            int64_t x = 0;
            if (got[f]) {
                x = v[c];
                last[c] = x;
            } else if (hold && ever[f]) {
                x = last[c];
            }
            if (x < INT32_MIN_VALUE || x > INT32_MAX_VALUE) goto not_implemented;
            row[c] = (int32_t)x;
        }
        Py_ssize_t count = PyLong_AsSsize_t(PyList_GET_ITEM(counts, p)); /* checked above */
        for (Py_ssize_t k = 0; k < count; k++) {
            memcpy(mask_at, present, NUM_FAPS);
            mask_at += NUM_FAPS;
            memcpy(value_at, row, sizeof row);
            value_at += sizeof row;
        }
    }
    result = PyTuple_Pack(2, mask_out, value_out);
    goto done;
not_implemented:
    result = Py_NewRef(Py_NotImplemented);
done:
    Py_XDECREF(masks);
    Py_XDECREF(counts);
    Py_XDECREF(mask_out);
    Py_XDECREF(value_out);
    PyBuffer_Release(&vbuf);
    PyBuffer_Release(&fbuf);
    PyBuffer_Release(&lbuf);
    PyBuffer_Release(&cbuf);
    return result;
}

/* ---- module ------------------------------------------------------------------------------------------- */

static PyObject *fbacore_configure(PyObject *Py_UNUSED(module), PyObject *args) {
    PyObject *eos, *stuffing, *usage, *bounds;
    if (!PyArg_ParseTuple(args, "OOOO:_configure", &eos, &stuffing, &usage, &bounds)) return NULL;
    int64_t got[NUM_GROUPS + 1];
    if (load_int64s(bounds, got, NUM_GROUPS + 1, "group bounds") < 0) return NULL;
    for (int g = 0; g <= NUM_GROUPS; g++) { /* all checked before any is taken */
        if (got[g] < 0 || got[g] > NUM_FAPS || (g && got[g] < got[g - 1]) || (g == 0 && got[g] != 0) ||
            (g == NUM_GROUPS && got[g] != NUM_FAPS)) {
            PyErr_SetString(PyExc_ValueError, "_configure: the group bounds must ascend from 0 to 68");
            return NULL;
        }
    }
    for (int g = 0; g <= NUM_GROUPS; g++) GROUP_BOUNDS[g] = (int)got[g];
    Py_XSETREF(EndOfStream_cls, Py_NewRef(eos));
    Py_XSETREF(StuffingError_cls, Py_NewRef(stuffing));
    Py_XSETREF(UsageError_cls, Py_NewRef(usage));
    Py_RETURN_NONE;
}

/* ---- division_misses: the reciprocal tables checked (tests/fba/test_core.py) ----------------------------
 * A reciprocal that is one too small first fails at the largest multiple of d, one too large just below a
 * multiple; so every d is tried at n = q*d - 1, q*d and q*d + d - 1 for the smallest and largest q the coder
 * can give and a spread between.  Returns the (d, n) pairs where the table's quotient is not n / d. */
static PyObject *fbacore_division_misses(PyObject *Py_UNUSED(module), PyObject *Py_UNUSED(ignored)) {
    PyObject *misses = PyList_New(0);
    if (misses == NULL) return NULL;
    for (int pass = 0; pass < 2; pass++) {
        uint64_t d_first = pass ? Q1 + 1 : 2, d_last = pass ? TOP + 1 : Q1;
        /* n below these: every 32-bit dividend (the coder's products, quant_level's), and length x count */
        uint64_t n_limit = pass ? (UINT64_C(65536) * Q1) : (UINT64_C(1) << 32);
        for (uint64_t d = d_first; d <= d_last; d++) {
            uint64_t q_max = (n_limit - 1) / d;
            for (uint64_t i = 0; i <= 64; i++) {
                uint64_t q = i < 32 ? i + 1 : (i < 63 ? q_max / 32 * (i - 31) : q_max - (i - 63));
                uint64_t candidates[3] = {q * d - 1, q * d, q * d + d - 1};
                for (int c = 0; c < 3; c++) {
                    uint64_t n = candidates[c];
                    if (n >= n_limit) continue;
                    uint64_t got = pass ? (n * RECIPROCAL_LENGTH[d]) >> LENGTH_SHIFT : mul_high(n, RECIPROCAL[d]);
                    uint64_t halves = pass ? got : mul_high_halves(n, RECIPROCAL[d]);
                    if (got != n / d || halves != n / d) {
                        PyObject *pair = Py_BuildValue("(KK)", (unsigned long long)d, (unsigned long long)n);
                        if (pair == NULL || PyList_Append(misses, pair) < 0) {
                            Py_XDECREF(pair);
                            Py_DECREF(misses);
                            return NULL;
                        }
                        Py_DECREF(pair);
                    }
                }
            }
        }
    }
    return misses;
}

static PyMethodDef fbacore_methods[] = {
    {"_configure", fbacore_configure, METH_VARARGS,
     "_configure(EndOfStream, StuffingError, UsageError, GROUP_BOUNDS): the classes the core raises and the FAP "
     "groups (core.py calls it)"},
    {"division_misses", fbacore_division_misses, METH_NOARGS,
     "division_misses() -> [(d, n)]: where the coder's reciprocal tables do not give n / d (a test's check)"},
    {"decode_segment", fbacore_decode_segment, METH_VARARGS,
     "decode_segment(data, nbits, pos, models, offsets=None) -> (symbols, end): arith.decode_segment"},
    {"encode_segment", fbacore_encode_segment, METH_VARARGS,
     "encode_segment(models, symbols, slack=None) -> (value, nbits): arith.encode_segment"},
    {"p_levels", fbacore_p_levels, METH_VARARGS,
     "p_levels(x, recon, high, low, limit, nvis) -> (viseme, expression, faps) | None: encoder._PLevels"},
    {"apply_p_levels", fbacore_apply_p_levels, METH_VARARGS,
     "apply_p_levels(recon, high, low, viseme, expression, faps, defs, has_viseme, has_expression) -> bool: "
     "layout.apply_p_levels"},
    {"frames_from_rows", fbacore_frames_from_rows, METH_VARARGS,
     "frames_from_rows(values, masks, counts, field_fap, lr, clamped, hold, lr_copy, clamp, max_frames) -> "
     "(mask, values) | NotImplemented: planes.frames_from_planes"},
    {"plan_p_run", fbacore_plan_p_run, METH_VARARGS,
     "plan_p_run(values, mask, k0, mask_row, recon, qhigh, qlow, limit, nvis, ahigh, alow, has_viseme, "
     "has_expression, skip_frames, intra_due) -> (k_stop, skipped, frames, skips, levels, defs, maxima, minima) "
     "| NotImplemented: encoder.plan over a run of P frames"},
    {"encode_p_run", fbacore_encode_p_run, METH_VARARGS,
     "encode_p_run(vis, vis_min, expr, expr_min, low, low_min, has_viseme, has_expression, viseme, expression, "
     "faps, defs, skips, max_frames) -> (count, bits, ends, segments): encoder._p_payload for a run of P planes "
     "(the levels as lists per plane, or compact: levels bytes, None, None, defs bytes)"},
    {"range_codes", fbacore_range_codes, METH_VARARGS,
     "range_codes(faps, highs, lows, fap_quant, defaults) -> [(i_max, i_min, p_max, p_min), ...] | NotImplemented: "
     "encoder._range_codes' codes of an I plane"},
    {"level_bounds", fbacore_level_bounds, METH_VARARGS,
     "level_bounds(rows, width) -> (maxima, minima) | NotImplemented: encoder._range_codes' per-FAP bounds"},
    {"join_planes", fbacore_join_planes, METH_VARARGS,
     "join_planes(payloads, starts, segments, base) -> (data, nbits, boundaries, spans) | NotImplemented: "
     "encoder._assemble's planes"},
    {"zero_tails", fbacore_zero_tails, METH_VARARGS,
     "zero_tails(data, spans, count) -> indices | NotImplemented: the segments ending in count zeros "
     "(encoder._legacy_safe)"},
    {"i_plane_head", fbacore_i_plane_head, METH_VARARGS,
     "i_plane_head(data, nbits, pos, start_code_seen, skip_limit) -> fields | None: an I plane's header and data "
     "up to its segments (stream_decoder.StreamDecoder._fast_i_plane)"},
    {"i_plane_body", fbacore_i_plane_body, METH_VARARGS,
     "i_plane_body(data, nbits, pos, new_codes, flags, codes, layout_table, bounds, high, recon, p_high, p_low) "
     "-> (end, i_max, i_min, p_max, p_min, i_sizes, low_models, high_models, p_high, p_low) | None: an I plane "
     "after its header (stream_decoder.StreamDecoder._fast_i_plane)"},
    {"encode_i_plane", fbacore_encode_i_plane, METH_VARARGS,
     "encode_i_plane(header, fap_quant, mask_types, mask, new_codes, codes, layout_table, bounds, high, viseme, "
     "expression, faps, defs) -> (bits, ends, segments, i_max, i_min, p_max, p_min, i_sizes, low_models, "
     "high_models) | None: an I plane written (encoder._compiled_i_payload)"},
    {"decode_p_run", fbacore_decode_p_run, METH_VARARGS,
     "decode_p_run(data, nbits, pos, start_code_seen, vis, expr, low, high_table, low_table, recon, rows_values, "
     "next_frame, max_frames, first_index, fap_quant) -> (pos, records, frames, counts, pending, next_frame): "
     "a run of P planes (fast_planes._compiled_p_run)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef fbacore_module = {
    PyModuleDef_HEAD_INIT, "_fbacore", "The compiled FAP-stream core (see core.py).", -1, fbacore_methods,
};

PyMODINIT_FUNC PyInit__fbacore(void) {
    if (PyType_Ready(&ModelType) < 0) return NULL;
    reciprocals_init();
    PyObject *module = PyModule_Create(&fbacore_module);
    if (module == NULL) return NULL;
    /* Until core.py registers mpeg4fa's classes, errors are plain ValueErrors. */
    EndOfStream_cls = Py_NewRef(PyExc_ValueError);
    StuffingError_cls = Py_NewRef(PyExc_ValueError);
    UsageError_cls = Py_NewRef(PyExc_ValueError);
    if (PyModule_AddObjectRef(module, "Model", (PyObject *)&ModelType) < 0) {
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
