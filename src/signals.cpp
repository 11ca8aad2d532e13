#include "src/signals.hpp"

#include <unistd.h>

#include <csignal>
#include <initializer_list>

namespace jamdem {

namespace {

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop_signal(int signal) {
  if (g_stop != 0 && signal == SIGINT) {
    constexpr char msg[] = "\njamdem: second interrupt, exiting now (resume from the last checkpoint)\n";
    (void)!::write(2, msg, sizeof msg - 1);
    ::_exit(130);
  }
  g_stop = signal;
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

int stop_requested() { return g_stop; }

const char* signal_name(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
  }
  return "a signal";
}

}  // namespace jamdem
