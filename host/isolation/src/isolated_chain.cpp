#include "aie/isolation/isolated_chain.hpp"
namespace aie::isolation {
int serve_chain(int, char**) { return 2; }
}  // namespace aie::isolation
