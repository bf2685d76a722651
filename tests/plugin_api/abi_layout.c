/* The ABI's layout, pinned: every public struct's size and every field's
 * offset, and the values of the enumerated constants. A change here breaks
 * every plugin built before it. Compiled as C11 (for _Static_assert) against
 * the current header, and with AIE_LAYOUT_1_0 against the frozen ABI 1.0
 * header (abi_1_0/), so that the 1.0 part of both is proved to be the same. */
#include <stddef.h>
#include <stdint.h>

#include "aie/plugin_api.h"

#define AT(type, field, offset) _Static_assert(offsetof(type, field) == (offset), #type "." #field " moved")
#define SIZE(type, size) _Static_assert(sizeof(type) == (size), "sizeof(" #type ") changed")
#define WIDTH(type, field, size) _Static_assert(sizeof(((type *)0)->field) == (size), #type "." #field " changed width")
#define VALUE(name, value) _Static_assert((name) == (value), #name " renumbered")

/* Values are the same on every data model. */
VALUE(AIE_ABI_VERSION, 1);
VALUE(AIE_OK, 0);
VALUE(AIE_ERR_INVALID_ARGUMENT, 1);
VALUE(AIE_ERR_UNSUPPORTED_IMAGE, 2);
VALUE(AIE_ERR_OUT_OF_RANGE, 3);
VALUE(AIE_ERR_NOT_SUPPORTED, 4);
VALUE(AIE_ERR_INTERNAL, 5);
VALUE(AIE_KIND_CLASSIFIER, 1);
VALUE(AIE_KIND_ENHANCER, 2);
VALUE(AIE_KIND_FUSION, 3);
VALUE(AIE_PIXEL_GRAY8, 1);
VALUE(AIE_PIXEL_BGR8, 2);
VALUE(AIE_PIXEL_BGRA8, 3);
VALUE(AIE_PIXEL_GRAY16, 4);

/* The fields that were enums in 1.0 are 4 bytes wide (what GCC and Clang
 * gave those enums, now fixed). */
WIDTH(aie_image, format, 4);
WIDTH(aie_plugin, kind, 4);
WIDTH(aie_plugin, abi_version, 4);
WIDTH(aie_plugin, struct_size, 4);

#ifndef AIE_LAYOUT_1_0
VALUE(AIE_ABI_MAJOR, 1);
VALUE(AIE_ABI_MINOR, 1);
_Static_assert(sizeof(aie_status) == 4, "aie_status changed width");
VALUE(AIE_FLAG_STATELESS, 0x1);
VALUE(AIE_FLAG_STATEFUL_IN_ORDER, 0x2);
VALUE(AIE_FLAG_PARALLEL_SAFE, 0x4);
VALUE(AIE_FLAGS_KNOWN, 0x7);
VALUE(AIE_LOG_TRACE, 0);
VALUE(AIE_LOG_DEBUG, 1);
VALUE(AIE_LOG_INFO, 2);
VALUE(AIE_LOG_WARN, 3);
VALUE(AIE_LOG_ERROR, 4);
WIDTH(aie_plugin, abi_minor, 4);
WIDTH(aie_plugin, flags, 4);
WIDTH(aie_frame_context, struct_size, 4);
WIDTH(aie_frame_context, frame_index, 8);
WIDTH(aie_frame_context, timestamp, 8);
WIDTH(aie_frame_context, run_id, 8);
WIDTH(aie_host_services, struct_size, 4);
#endif

/* Offsets and sizes on LP64 (Linux and macOS on x86-64 and AArch64), the
 * data model the host is built for; elsewhere only the values above hold. */
#if UINTPTR_MAX == 0xffffffffffffffffu && SIZE_MAX == 0xffffffffffffffffu
AT(aie_image, width, 0);
AT(aie_image, height, 4);
AT(aie_image, stride, 8);
AT(aie_image, channels, 16);
AT(aie_image, format, 20);
AT(aie_image, data, 24);
SIZE(aie_image, 32);

AT(aie_blob, data, 0);
AT(aie_blob, size, 8);
SIZE(aie_blob, 16);

AT(aie_plugin, abi_version, 0);
AT(aie_plugin, struct_size, 4);
AT(aie_plugin, kind, 8);
AT(aie_plugin, name, 16);
AT(aie_plugin, version, 24);
AT(aie_plugin, description, 32);
AT(aie_plugin, describe, 40);
AT(aie_plugin, create, 48);
AT(aie_plugin, destroy, 56);
AT(aie_plugin, last_error, 64);
AT(aie_plugin, classify, 72);
AT(aie_plugin, enhance, 80);
AT(aie_plugin, plan, 88);

#ifdef AIE_LAYOUT_1_0
/* The first published table ends after plan. */
SIZE(aie_plugin, 96);
#else
VALUE(AIE_PLUGIN_SIZE_1_0, 96);
/* ABI 1.1, appended after the 1.0 table. */
AT(aie_plugin, abi_minor, 96);
AT(aie_plugin, flags, 100);
AT(aie_plugin, create_with_host, 104);
AT(aie_plugin, classify_frame, 112);
AT(aie_plugin, enhance_frame, 120);
AT(aie_plugin, plan_frame, 128);
SIZE(aie_plugin, 136);

AT(aie_frame_context, struct_size, 0);
AT(aie_frame_context, reserved, 4);
AT(aie_frame_context, frame_index, 8);
AT(aie_frame_context, timestamp, 16);
AT(aie_frame_context, run_id, 24);
SIZE(aie_frame_context, 32);

AT(aie_host_services, struct_size, 0);
AT(aie_host_services, abi_major, 4);
AT(aie_host_services, abi_minor, 8);
AT(aie_host_services, reserved, 12);
AT(aie_host_services, host_data, 16);
AT(aie_host_services, log, 24);
AT(aie_host_services, monotonic_ns, 32);
SIZE(aie_host_services, 40);
#endif
#endif

int main(void) { return 0; }
