#pragma once
// SIGINT, SIGTERM and SIGHUP ask the run to stop at the next step boundary
// (it then writes a checkpoint and exits cleanly). A second SIGINT exits at
// once; that is safe too, because checkpoints are written atomically.
namespace jamdem {

void install_stop_handlers();
// The signal that asked to stop, or 0.
int stop_requested();
const char* signal_name(int signal);

}  // namespace jamdem
