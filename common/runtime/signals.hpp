#pragma once
// SIGINT/SIGTERM handling: the handler only sets a flag; loops poll stop_requested().
namespace blf::runtime {

void install_stop_handlers();
bool stop_requested();
void request_stop();
int stop_signal();  // the signal that asked to stop, 0 if none

}  // namespace blf::runtime
