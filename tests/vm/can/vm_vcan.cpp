// Runs in the test VM: virtual CAN interfaces over rtnetlink (tests/support/vcan.hpp), for the CAN tier's set-up and
// fault injection from the test itself.
//   vm_vcan add|del|up|down NAME        exit 0, or the errno's text on stderr and exit 1 (2 for usage)
#include <cstdio>
#include <cstring>
#include <string>

#include "vcan.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: vm_vcan add|del|up|down NAME\n");
    return 2;
  }
  const std::string op = argv[1], name = argv[2];
  int e = 0;
  if (op == "add") {
    e = imurt::test::vcan_add(name);
    if (e == 0) e = imurt::test::link_set_up(name, true);
  } else if (op == "del") {
    e = imurt::test::vcan_del(name);
  } else if (op == "up" || op == "down") {
    e = imurt::test::link_set_up(name, op == "up");
  } else {
    std::fprintf(stderr, "vm_vcan: unknown operation %s (add, del, up, down)\n", op.c_str());
    return 2;
  }
  if (e != 0) {
    std::fprintf(stderr, "vm_vcan: %s %s: %s\n", op.c_str(), name.c_str(), std::strerror(e));
    return 1;
  }
  return 0;
}
