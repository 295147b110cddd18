/* The compiled .fap writer: the frame lines of the canonical form (table/fapfile.py fap_frame_lines), fast.
 *
 * A decoded 20-minute stream is 30,000 frames of up to 76 values; formatting them in Python took about as
 * long as decoding them with the compiled FAP core.  This builds the same text in one pass: per frame the
 * 68 mask flags ("0"/"1", single spaces), then the frame index and the values of the fields whose FAP is
 * in the mask, lines joined by LF with no final LF (what "\n".join(fap_frame_lines(...)) gives).
 * tests/table/test_fapformat.py checks it against the Python writer byte for byte; fapfile.py falls back to
 * the Python one where this was not built (setup.py: optional) or MPEG4FA_PURE=1. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define NUM_FAPS 68

/* Decimal digits of v (int64 range), written at out; returns their count. */
static int put_int(char *out, int64_t v) {
    char tmp[24];
    int n = 0;
    uint64_t u = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
    do {
        tmp[n++] = (char)('0' + u % 10);
        u /= 10;
    } while (u);
    int len = 0;
    if (v < 0) out[len++] = '-';
    while (n) out[len++] = tmp[--n];
    return len;
}

/* frame_lines(mask, values, frames, first_index, field_fap) -> str
 *   mask: frames x 68 bytes, each 0 or 1 (a C-contiguous bool array's buffer)
 *   values: frames x len(field_fap) int32 values in native byte order
 *   field_fap: per field, the 0-based index of its FAP in the mask */
static PyObject *frame_lines(PyObject *Py_UNUSED(module), PyObject *args) {
    Py_buffer mask, values, fields;
    Py_ssize_t frames;
    long long first;
    if (!PyArg_ParseTuple(args, "y*y*nLy*", &mask, &values, &frames, &first, &fields)) return NULL;
    PyObject *result = NULL;
    char *buf = NULL;
    Py_ssize_t nfields = fields.len;
    const unsigned char *fap_of = fields.buf;
    if (frames < 0 || nfields <= 0 || mask.len != frames * NUM_FAPS ||
        values.len != frames * nfields * (Py_ssize_t)sizeof(int32_t)) {
        PyErr_SetString(PyExc_ValueError, "frame_lines: buffer sizes do not match the frame count");
        goto done;
    }
    for (Py_ssize_t f = 0; f < nfields; f++) {
        if (fap_of[f] >= NUM_FAPS) {
            PyErr_SetString(PyExc_ValueError, "frame_lines: a field's FAP index is out of range");
            goto done;
        }
    }
    /* Per frame at most: the flags (2 x 68), the index (20 digits and a sign), each value (11 and a space),
     * two LFs.  Bounded by the table's frame cap, checked against overflow all the same. */
    Py_ssize_t per_frame = 2 * NUM_FAPS + 22 + 12 * nfields + 2;
    if (frames > PY_SSIZE_T_MAX / per_frame) {
        PyErr_NoMemory();
        goto done;
    }
    buf = PyMem_Malloc(frames ? (size_t)(frames * per_frame) : 1);
    if (buf == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    const unsigned char *m = mask.buf;
    const int32_t *v = values.buf;
    char *out = buf;
    for (Py_ssize_t k = 0; k < frames; k++, m += NUM_FAPS, v += nfields) {
        if (k) *out++ = '\n';
        for (int i = 0; i < NUM_FAPS; i++) {
            *out++ = m[i] ? '1' : '0';
            *out++ = ' ';
        }
        out[-1] = '\n';
        out += put_int(out, (int64_t)first + k);
        for (Py_ssize_t f = 0; f < nfields; f++) {
            if (m[fap_of[f]]) {
                *out++ = ' ';
                out += put_int(out, v[f]);
            }
        }
    }
    result = PyUnicode_DecodeASCII(buf, out - buf, "strict");
done:
    PyMem_Free(buf);
    PyBuffer_Release(&mask);
    PyBuffer_Release(&values);
    PyBuffer_Release(&fields);
    return result;
}

static PyMethodDef methods[] = {
    {"frame_lines", frame_lines, METH_VARARGS, "The .fap frame lines of a table's buffers, joined by LF."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_fapformat", NULL, -1, methods};

PyMODINIT_FUNC PyInit__fapformat(void) { return PyModule_Create(&module); }
