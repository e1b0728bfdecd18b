// CMake's trial build of src/train/nccl_backend.cpp links this: the NCCL group must compile and link.
#include "train/nccl_backend.hpp"

int main() { return motionlab::train::dist::nccl_built() ? 0 : 1; }
