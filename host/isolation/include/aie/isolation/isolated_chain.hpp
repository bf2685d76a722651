#pragma once
namespace aie::isolation {
// The chain mode of aie-plugin-host (argc/argv after "chain").
int serve_chain(int argc, char** argv);
}  // namespace aie::isolation
