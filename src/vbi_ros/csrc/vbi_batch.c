/* _vbi_batch: batched publish and take of serialised messages over rcl, the GIL released.
 *
 * publish(publisher, data, offsets) -> int
 *     Publish the messages data[offsets[i]:offsets[i+1]] (i = 0 .. n-1) with
 *     rcl_publish_serialized_message, in order; `publisher` is the address of an rcl_publisher_t
 *     (rclpy's Publisher.handle.pointer), `data` any contiguous bytes-like object, `offsets` a
 *     contiguous buffer of n+1 native int64 (numpy int64), non-decreasing, within data.
 *     Returns n. An rcl error raises _vbi_batch.Error (after the messages before it went out).
 *
 * take(subscription, max_count) -> (bytes data, bytes offsets)
 *     Take up to max_count messages (0: all it holds) with rcl_take_serialized_message from the
 *     rcl_subscription_t at that address (an rclpy Subscription handle's pointer): their bytes
 *     one after the other and the n+1 native int64 offsets (as bytes, for numpy.frombuffer).
 *
 * The caller keeps the rclpy handles alive and in use (`with handle:`) during a call.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <rcl/error_handling.h>
#include <rcl/publisher.h>
#include <rcl/subscription.h>
#include <rmw/serialized_message.h>

static PyObject *BatchError;

static PyObject *raise_rcl(const char *what, rcl_ret_t ret)
{
  PyErr_Format(BatchError, "%s failed (rcl return code %d): %s", what, (int)ret, rcl_get_error_string().str);
  rcl_reset_error();
  return NULL;
}

static PyObject *batch_publish(PyObject *self, PyObject *args)
{
  (void)self;
  unsigned long long address;
  Py_buffer data, offsets;
  if (!PyArg_ParseTuple(args, "Ky*y*", &address, &data, &offsets)) {
    return NULL;
  }
  PyObject *result = NULL;
  const rcl_publisher_t *publisher = (const rcl_publisher_t *)(uintptr_t)address;
  if (publisher == NULL) {
    PyErr_SetString(PyExc_ValueError, "publisher address is 0");
    goto done;
  }
  if (offsets.len % (Py_ssize_t)sizeof(int64_t) != 0 || offsets.len < (Py_ssize_t)sizeof(int64_t)) {
    PyErr_SetString(PyExc_ValueError, "offsets must hold n+1 int64 values (n >= 0)");
    goto done;
  }
  Py_ssize_t n = offsets.len / (Py_ssize_t)sizeof(int64_t) - 1;
  const int64_t *off = (const int64_t *)offsets.buf;
  if (off[0] < 0 || off[n] > (int64_t)data.len) {
    PyErr_Format(PyExc_ValueError, "offsets span [%lld, %lld], outside the %zd bytes of data",
                 (long long)off[0], (long long)off[n], data.len);
    goto done;
  }
  for (Py_ssize_t i = 0; i < n; ++i) {
    if (off[i + 1] < off[i]) {
      PyErr_Format(PyExc_ValueError, "offsets decrease at %zd (%lld after %lld)", i + 1,
                   (long long)off[i + 1], (long long)off[i]);
      goto done;
    }
  }
  rcl_ret_t ret = RCL_RET_OK;
  Py_ssize_t sent = 0;
  Py_BEGIN_ALLOW_THREADS
  rcl_serialized_message_t msg = rmw_get_zero_initialized_serialized_message();
  msg.allocator = rcutils_get_default_allocator();
  for (; sent < n; ++sent) {
    msg.buffer = (uint8_t *)data.buf + off[sent];
    msg.buffer_length = (size_t)(off[sent + 1] - off[sent]);
    msg.buffer_capacity = msg.buffer_length;
    ret = rcl_publish_serialized_message(publisher, &msg, NULL);
    if (ret != RCL_RET_OK) {
      break;
    }
  }
  Py_END_ALLOW_THREADS
  if (ret != RCL_RET_OK) {
    raise_rcl("rcl_publish_serialized_message", ret);
    goto done;
  }
  result = PyLong_FromSsize_t(sent);
done:
  PyBuffer_Release(&data);
  PyBuffer_Release(&offsets);
  return result;
}

static PyObject *batch_take(PyObject *self, PyObject *args)
{
  (void)self;
  unsigned long long address;
  Py_ssize_t max_count = 0;
  if (!PyArg_ParseTuple(args, "K|n", &address, &max_count)) {
    return NULL;
  }
  const rcl_subscription_t *subscription = (const rcl_subscription_t *)(uintptr_t)address;
  if (subscription == NULL) {
    PyErr_SetString(PyExc_ValueError, "subscription address is 0");
    return NULL;
  }
  if (max_count < 0) {
    PyErr_SetString(PyExc_ValueError, "max_count must be >= 0 (0: everything held)");
    return NULL;
  }
  size_t cap = 1 << 16, used = 0, n_cap = 256, n = 0;
  uint8_t *buf = malloc(cap);
  int64_t *off = malloc(n_cap * sizeof(int64_t));
  rcl_ret_t ret = RCL_RET_OK, fini = RCL_RET_OK;
  int oom = 0;
  if (buf == NULL || off == NULL) {
    free(buf);
    free(off);
    return PyErr_NoMemory();
  }
  off[0] = 0;
  Py_BEGIN_ALLOW_THREADS
  rcutils_allocator_t allocator = rcutils_get_default_allocator();
  rcl_serialized_message_t msg = rmw_get_zero_initialized_serialized_message();
  ret = rmw_serialized_message_init(&msg, 512, &allocator);
  while (ret == RCL_RET_OK && (max_count == 0 || (Py_ssize_t)n < max_count)) {
    rmw_message_info_t info = rmw_get_zero_initialized_message_info();
    ret = rcl_take_serialized_message(subscription, &msg, &info, NULL);
    if (ret != RCL_RET_OK) {
      break;
    }
    if (used + msg.buffer_length > cap) {
      while (used + msg.buffer_length > cap) {
        cap *= 2;
      }
      uint8_t *grown = realloc(buf, cap);
      if (grown == NULL) {
        oom = 1;
        break;
      }
      buf = grown;
    }
    if (n + 2 > n_cap) {
      n_cap *= 2;
      int64_t *grown = realloc(off, n_cap * sizeof(int64_t));
      if (grown == NULL) {
        oom = 1;
        break;
      }
      off = grown;
    }
    memcpy(buf + used, msg.buffer, msg.buffer_length);
    used += msg.buffer_length;
    off[++n] = (int64_t)used;
  }
  if (msg.buffer != NULL) {
    fini = rmw_serialized_message_fini(&msg);
  }
  Py_END_ALLOW_THREADS
  PyObject *result = NULL;
  if (oom) {
    PyErr_NoMemory();
  } else if (ret != RCL_RET_OK && ret != RCL_RET_SUBSCRIPTION_TAKE_FAILED) {
    raise_rcl(n == 0 ? "rcl_take_serialized_message" : "rcl_take_serialized_message (after some)", ret);
  } else if (fini != RCL_RET_OK) {
    raise_rcl("rmw_serialized_message_fini", fini);
  } else {
    result = Py_BuildValue("(y#y#)", (const char *)buf, (Py_ssize_t)used, (const char *)off,
                           (Py_ssize_t)((n + 1) * sizeof(int64_t)));
  }
  free(buf);
  free(off);
  return result;
}

static PyMethodDef methods[] = {
  {"publish", batch_publish, METH_VARARGS,
   "publish(publisher_address, data, offsets) -> n: publish data[offsets[i]:offsets[i+1]] in order"},
  {"take", batch_take, METH_VARARGS,
   "take(subscription_address, max_count=0) -> (data, offsets): take what the subscription holds"},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_vbi_batch",
  "Batched publish and take of serialised messages over rcl (the GIL released).", -1, methods,
  NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__vbi_batch(void)
{
  PyObject *m = PyModule_Create(&module);
  if (m == NULL) {
    return NULL;
  }
  BatchError = PyErr_NewException("_vbi_batch.Error", PyExc_RuntimeError, NULL);
  if (BatchError == NULL || PyModule_AddObjectRef(m, "Error", BatchError) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
