/*
 * AIE plugin ABI — the stable C contract between the host (`aie`) and its
 * plugins (classifiers, enhancers, fusion strategies).
 *
 * Versioning
 *   A plugin exports exactly one symbol, AIE_PLUGIN_ENTRY_SYMBOL, of type
 *   aie_plugin_entry_fn. The host passes the ABI version it speaks; the plugin
 *   returns a pointer to a static aie_plugin descriptor (or NULL when it cannot
 *   serve that host). The first two fields of aie_plugin (abi_version,
 *   struct_size) never move, so any host can read them and refuse a plugin of
 *   another ABI with both numbers in the message. New fields are only ever
 *   appended; struct_size tells the host which ones exist.
 *
 * Ownership
 *   - The host owns every aie_image passed in, including the output image of
 *     an enhancer: the host allocates it with the input's width, height and
 *     format before the call. A plugin never frees or keeps host memory.
 *   - Blobs (aie_blob) written by a plugin point into memory the plugin owns.
 *     They stay valid until the next call on the same instance, or until the
 *     instance is destroyed. The descriptor blob of describe() and the
 *     aie_plugin struct are static: valid while the library is loaded.
 *   - Strings returned by last_error() follow the blob rule.
 *
 * Threads
 *   One instance is used by one thread at a time; different instances of the
 *   same plugin may run concurrently in different threads. describe() and the
 *   entry function are thread-safe. The host creates one instance per worker
 *   thread for parallel chains.
 *
 * Errors
 *   Every call returns an aie_status. No C++ exception may cross this
 *   boundary: the C++ SDK (aie/sdk/plugin.hpp) catches them and turns them
 *   into AIE_ERR_INTERNAL with the message available from last_error().
 *
 * Payloads
 *   Structured data (parameters, descriptors, results, plans, metrics) is
 *   serialized Protobuf, messages of package aie.v1 (plugin-api/proto).
 *
 * This header is C99 and must stay so.
 */
#ifndef AIE_PLUGIN_API_H
#define AIE_PLUGIN_API_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ABI this header describes. Bumped only on an incompatible change. */
#define AIE_ABI_VERSION 1u

#define AIE_PLUGIN_ENTRY_SYMBOL "aie_plugin_entry"

#if defined(_WIN32)
#define AIE_PLUGIN_EXPORT __declspec(dllexport)
#else
#define AIE_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

typedef enum aie_status {
  AIE_OK = 0,
  AIE_ERR_INVALID_ARGUMENT = 1, /* bad pointer, bad payload, bad parameter */
  AIE_ERR_UNSUPPORTED_IMAGE = 2, /* format, channels or size not handled */
  AIE_ERR_OUT_OF_RANGE = 3,      /* a parameter outside its declared range */
  AIE_ERR_NOT_SUPPORTED = 4,     /* call not offered by this plugin kind */
  AIE_ERR_INTERNAL = 5           /* anything else; see last_error() */
} aie_status;

typedef enum aie_plugin_kind {
  AIE_KIND_CLASSIFIER = 1, /* image -> aie.v1.ClassifierResult */
  AIE_KIND_ENHANCER = 2,   /* image -> image + aie.v1.EnhancerMetrics */
  AIE_KIND_FUSION = 3      /* aie.v1.FrameAssessment -> aie.v1.EnhancementPlan */
} aie_plugin_kind;

typedef enum aie_pixel_format {
  AIE_PIXEL_GRAY8 = 1,  /* 1 channel, 8 bit */
  AIE_PIXEL_BGR8 = 2,   /* 3 channels, 8 bit, B G R order */
  AIE_PIXEL_BGRA8 = 3,  /* 4 channels, 8 bit */
  AIE_PIXEL_GRAY16 = 4  /* 1 channel, 16 bit */
} aie_pixel_format;

/* A view of pixels someone else owns. stride is in bytes between rows. */
typedef struct aie_image {
  int32_t width;
  int32_t height;
  size_t stride;
  int32_t channels;
  aie_pixel_format format;
  uint8_t *data;
} aie_image;

/* Bytes owned by the plugin (see the ownership rules above). */
typedef struct aie_blob {
  const uint8_t *data;
  size_t size;
} aie_blob;

typedef struct aie_instance aie_instance; /* opaque, plugin-defined */

typedef struct aie_plugin {
  /* --- fixed forever --- */
  uint32_t abi_version; /* AIE_ABI_VERSION the plugin was built against */
  uint32_t struct_size; /* sizeof(aie_plugin) in the plugin's build */
  /* --- ABI 1 --- */
  aie_plugin_kind kind;
  const char *name;        /* unique plugin name, [a-z0-9_]+ */
  const char *version;     /* semantic version of the plugin, "1.2.0" */
  const char *description; /* one line */

  /* Serialized aie.v1.PluginDescriptor (parameters with types, defaults,
   * ranges and meaning). Static storage. */
  aie_status (*describe)(aie_blob *descriptor);

  /* Create an instance from a serialized aie.v1.ParamSet (may be empty:
   * params == NULL, size 0). Unknown or out-of-range parameters are refused.
   * On failure *out is NULL and a NUL-terminated message is written into
   * error (host-owned, capacity error_capacity, may be 0). */
  aie_status (*create)(const uint8_t *params, size_t params_size,
                       aie_instance **out, char *error,
                       size_t error_capacity);
  void (*destroy)(aie_instance *instance);

  /* Message of the last failed call on this instance ("" if none). */
  const char *(*last_error)(const aie_instance *instance);

  /* Kind-specific processing; the entries of other kinds are NULL. */

  /* classifier: result is a serialized aie.v1.ClassifierResult. */
  aie_status (*classify)(aie_instance *instance, const aie_image *input,
                         aie_blob *result);

  /* enhancer: output is allocated by the host with the input's geometry and
   * format. overrides is a serialized aie.v1.ParamSet applied to this call
   * only (NULL/0 for none), validated like create's parameters. metrics is
   * a serialized aie.v1.EnhancerMetrics. */
  aie_status (*enhance)(aie_instance *instance, const aie_image *input,
                        aie_image *output, const uint8_t *overrides,
                        size_t overrides_size, aie_blob *metrics);

  /* fusion: assessment is a serialized aie.v1.FrameAssessment; plan is a
   * serialized aie.v1.EnhancementPlan. */
  aie_status (*plan)(aie_instance *instance, const uint8_t *assessment,
                     size_t assessment_size, aie_blob *plan);
} aie_plugin;

/* The one exported symbol. host_abi_version is the host's AIE_ABI_VERSION. */
typedef const aie_plugin *(*aie_plugin_entry_fn)(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif /* AIE_PLUGIN_API_H */
