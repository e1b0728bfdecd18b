// Torch-free entry point that makes the loss module's registries (penalty, loss) visible to `motionlab list`.
#pragma once

namespace motionlab::loss {
void ensure_registries();
}
