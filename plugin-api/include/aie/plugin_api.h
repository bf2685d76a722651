/*
 * AIE plugin ABI — the stable C contract between the host (`aie`) and its
 * plugins (classifiers, enhancers, fusion strategies). plugin-api/README.md
 * explains each rule at length; this header is the reference.
 *
 * Versioning (ABI major.minor)
 *   A plugin exports exactly one symbol, AIE_PLUGIN_ENTRY_SYMBOL, of type
 *   aie_plugin_entry_fn. The host passes its ABI major (AIE_ABI_VERSION); the
 *   plugin returns a pointer to a static aie_plugin table (or NULL when it
 *   cannot serve that host). The first two fields of aie_plugin
 *   (abi_version = the major, struct_size) never move, so any host can read
 *   them.
 *   - A new major is an incompatible change: a host refuses a table of
 *     another major, naming both.
 *   - A new minor only appends fields at the end of a struct. The host
 *     accepts any table at least AIE_PLUGIN_SIZE_1_0 bytes long (the size of
 *     the first published table, ABI 1.0) and treats every field that lies
 *     beyond the plugin's struct_size as absent (0 / NULL). A host never
 *     reads past min(struct_size, its own sizeof(aie_plugin)).
 *   - So a plugin built against an older minor keeps loading, and a plugin
 *     built against a newer minor runs on an older host as long as it fills
 *     the fields that host knows: every 1.0 field stays required (create and
 *     the kind's 1.0 call), the 1.1 calls are preferred when present. A
 *     plugin learns the host's version from aie_host_services (abi_major,
 *     abi_minor, struct_size), which create_with_host receives; a host
 *     without it (1.0) calls plain create.
 *   - The same rule holds for every struct that starts with struct_size
 *     (aie_host_services, aie_frame_context): read a field only when the
 *     struct_size you were given covers it.
 *   Enumerated values are fixed-width integers in every struct (int32_t with
 *   the AIE_* constants below), never C enums, whose width is the compiler's.
 *
 * Ownership
 *   - The host owns every aie_image passed in, including the output image of
 *     an enhancer: the host allocates it with the input's width, height and
 *     format before the call. A plugin writes its pixels and never frees,
 *     keeps, resizes or re-points it: the host checks the output view after
 *     every call and refuses a changed one as a failed frame.
 *   - Blobs (aie_blob) written by a plugin point into memory the plugin owns.
 *     They stay valid until the next call on the same instance, or until the
 *     instance is destroyed. The descriptor blob of describe() and the
 *     aie_plugin struct are static: valid while the library is loaded.
 *   - Strings returned by last_error() follow the blob rule.
 *   - The aie_host_services table and everything it points to stay valid
 *     until the instance created with it is destroyed; the aie_frame_context
 *     of a call is valid during that call only.
 *
 * Threads (declared in aie_plugin.flags, ABI 1.1)
 *   One instance is used by one thread at a time unless the plugin declares
 *   AIE_FLAG_PARALLEL_SAFE. describe() and the entry function are
 *   thread-safe. What else the host may do depends on the flags:
 *   - AIE_FLAG_STATELESS: a call's output depends only on its input and
 *     parameters. The host may run several frames at once and give each
 *     parallel branch its own instance, calling instances out of frame order.
 *   - AIE_FLAG_STATEFUL_IN_ORDER: the plugin keeps state between frames. The
 *     host uses one instance per chain, calls it from one thread at a time
 *     with frames in non-decreasing frame index within a run (a parallel
 *     group that uses it twice runs those branches one after the other).
 *   - AIE_FLAG_PARALLEL_SAFE (with STATELESS only): one instance may also be
 *     called from several threads at once.
 *   A table without flags (ABI 1.0, or flags == 0) is run as
 *   STATEFUL_IN_ORDER: the host cannot know it is safe to parallelise. A
 *   flag bit the host does not know, STATELESS together with
 *   STATEFUL_IN_ORDER, or PARALLEL_SAFE without STATELESS is refused.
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

/* The ABI this header describes: major.minor. */
#define AIE_ABI_MAJOR 1u
#define AIE_ABI_MINOR 1u
/* What aie_plugin.abi_version holds and the entry function receives: the
 * major (ABI 1.0 called it "the ABI version"). */
#define AIE_ABI_VERSION AIE_ABI_MAJOR

#define AIE_PLUGIN_ENTRY_SYMBOL "aie_plugin_entry"

#if defined(_WIN32)
#define AIE_PLUGIN_EXPORT __declspec(dllexport)
#else
#define AIE_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

/* Status of every call (the enum names its values only). */
typedef int32_t aie_status;
enum aie_status_value {
  AIE_OK = 0,
  AIE_ERR_INVALID_ARGUMENT = 1, /* bad pointer, bad payload, bad parameter */
  AIE_ERR_UNSUPPORTED_IMAGE = 2, /* format, channels or size not handled */
  AIE_ERR_OUT_OF_RANGE = 3,      /* a parameter outside its declared range */
  AIE_ERR_NOT_SUPPORTED = 4,     /* call not offered by this plugin kind */
  AIE_ERR_INTERNAL = 5           /* anything else; see last_error() */
};

typedef int32_t aie_plugin_kind;
enum aie_plugin_kind_value {
  AIE_KIND_CLASSIFIER = 1, /* image -> aie.v1.ClassifierResult */
  AIE_KIND_ENHANCER = 2,   /* image -> image + aie.v1.EnhancerMetrics */
  AIE_KIND_FUSION = 3      /* aie.v1.FrameAssessment -> aie.v1.EnhancementPlan */
};

typedef int32_t aie_pixel_format;
enum aie_pixel_format_value {
  AIE_PIXEL_GRAY8 = 1,  /* 1 channel, 8 bit */
  AIE_PIXEL_BGR8 = 2,   /* 3 channels, 8 bit, B G R order */
  AIE_PIXEL_BGRA8 = 3,  /* 4 channels, 8 bit */
  AIE_PIXEL_GRAY16 = 4  /* 1 channel, 16 bit */
};

/* aie_plugin.flags (ABI 1.1): how the host may run the plugin (see Threads). */
#define AIE_FLAG_STATELESS 0x1u
#define AIE_FLAG_STATEFUL_IN_ORDER 0x2u
#define AIE_FLAG_PARALLEL_SAFE 0x4u
/* Every flag this header defines; a host refuses any other bit. */
#define AIE_FLAGS_KNOWN (AIE_FLAG_STATELESS | AIE_FLAG_STATEFUL_IN_ORDER | AIE_FLAG_PARALLEL_SAFE)

/* Levels of aie_host_services.log (ABI 1.1), the order of the host's
 * --log-level. */
enum aie_log_level_value {
  AIE_LOG_TRACE = 0,
  AIE_LOG_DEBUG = 1,
  AIE_LOG_INFO = 2,
  AIE_LOG_WARN = 3,
  AIE_LOG_ERROR = 4
};

/* A view of pixels someone else owns. stride is in bytes between rows. */
typedef struct aie_image {
  int32_t width;
  int32_t height;
  size_t stride;
  int32_t channels;
  aie_pixel_format format; /* AIE_PIXEL_* */
  uint8_t *data;
} aie_image;

/* Bytes owned by the plugin (see the ownership rules above). */
typedef struct aie_blob {
  const uint8_t *data;
  size_t size;
} aie_blob;

/* ABI 1.1: the frame a call is about, passed on every classify_frame,
 * enhance_frame and plan_frame call. */
typedef struct aie_frame_context {
  uint32_t struct_size; /* sizeof(aie_frame_context) in the host's build */
  uint32_t reserved;    /* 0 */
  uint64_t frame_index; /* the frame's index in its sequence */
  double timestamp;     /* seconds, the sequence's clock */
  /* Changes when a new run (sequence) starts: a plugin that keeps state
   * resets it when run_id differs from the previous call's. Never 0. */
  uint64_t run_id;
} aie_frame_context;

/* ABI 1.1: what the host offers a plugin, passed to create_with_host. */
typedef struct aie_host_services {
  uint32_t struct_size; /* sizeof(aie_host_services) in the host's build */
  uint32_t abi_major;   /* the host's AIE_ABI_MAJOR */
  uint32_t abi_minor;   /* the host's AIE_ABI_MINOR */
  uint32_t reserved;    /* 0 */
  void *host_data;      /* pass it back to the functions below */
  /* One line (no trailing newline) into the host's log at an AIE_LOG_*
   * level; the host drops lines under its --log-level and names the plugin.
   * Thread-safe. */
  void (*log)(void *host_data, int32_t level, const char *message);
  /* Nanoseconds of a monotonic clock (for the plugin's own timing). */
  uint64_t (*monotonic_ns)(void *host_data);
} aie_host_services;

typedef struct aie_instance aie_instance; /* opaque, plugin-defined */

typedef struct aie_plugin {
  /* --- fixed forever --- */
  uint32_t abi_version; /* AIE_ABI_MAJOR the plugin was built against */
  uint32_t struct_size; /* sizeof(aie_plugin) in the plugin's build */
  /* --- ABI 1.0: the first published table, every field required --- */
  aie_plugin_kind kind;    /* AIE_KIND_* */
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

  /* --- ABI 1.1: absent (0 / NULL) when struct_size ends before them --- */
  uint32_t abi_minor; /* AIE_ABI_MINOR the plugin was built against */
  uint32_t flags;     /* AIE_FLAG_*; 0 = undeclared (run as STATEFUL_IN_ORDER) */

  /* create with the host's services (the host prefers it to create when it
   * is not NULL). host stays valid until destroy. */
  aie_status (*create_with_host)(const uint8_t *params, size_t params_size,
                                 const aie_host_services *host,
                                 aie_instance **out, char *error,
                                 size_t error_capacity);

  /* The kind's call with the frame it is about; the host prefers it to the
   * 1.0 call when it is not NULL. Arguments otherwise as the 1.0 call's. */
  aie_status (*classify_frame)(aie_instance *instance,
                               const aie_frame_context *frame,
                               const aie_image *input, aie_blob *result);
  aie_status (*enhance_frame)(aie_instance *instance,
                              const aie_frame_context *frame,
                              const aie_image *input, aie_image *output,
                              const uint8_t *overrides, size_t overrides_size,
                              aie_blob *metrics);
  aie_status (*plan_frame)(aie_instance *instance,
                           const aie_frame_context *frame,
                           const uint8_t *assessment, size_t assessment_size,
                           aie_blob *plan);
} aie_plugin;

/* The size of the ABI 1.0 table: the smallest a host of major 1 accepts. */
#define AIE_PLUGIN_SIZE_1_0 offsetof(aie_plugin, abi_minor)

/* Whether a struct that starts with struct_size (aie_plugin,
 * aie_host_services, aie_frame_context) holds `field`:
 *   if (AIE_HAS_FIELD(host, aie_host_services, log) && host->log) ... */
#define AIE_HAS_FIELD(ptr, type, field) \
  ((size_t)(ptr)->struct_size >= offsetof(type, field) + sizeof(((type *)0)->field))

/* The one exported symbol. host_abi_version is the host's AIE_ABI_MAJOR. */
typedef const aie_plugin *(*aie_plugin_entry_fn)(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif /* AIE_PLUGIN_API_H */
