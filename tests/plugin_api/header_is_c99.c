/* Uses every type of the ABI from C, so a C++-only construct fails to compile. */
#include "aie/plugin_api.h"

static aie_status describe(aie_blob *out) {
  out->data = 0;
  out->size = 0;
  return AIE_OK;
}

int main(void) {
  aie_plugin p = {0};
  aie_image img = {0};
  aie_blob blob = {0};
  p.abi_version = AIE_ABI_VERSION;
  p.struct_size = (uint32_t)sizeof p;
  p.kind = AIE_KIND_ENHANCER;
  p.describe = describe;
  img.format = AIE_PIXEL_BGR8;
  img.channels = 3;
  return (int)p.describe(&blob) + img.width;
}
