// Ctrl-C / SIGTERM handling shared by the offline programs: the handler only records the signal;
// each program polls it where stopping is safe, so that an interrupted run leaves either a
// complete output or none, and exits with 128 + the signal number (130, 143) like a shell.

#ifndef MSD_VO_TOOLS_INTERRUPTION_H
#define MSD_VO_TOOLS_INTERRUPTION_H

#include <csignal>

namespace msd_vo
{
namespace tools
{

/// Number of the first SIGINT / SIGTERM since installInterruptHandlers(); 0 while none came.
inline volatile std::sig_atomic_t g_interrupt_signal = 0;

inline void recordInterrupt(int signal_number)
{
  g_interrupt_signal = signal_number;
  std::signal(signal_number, SIG_DFL);  // a second Ctrl-C ends the program at once
}

inline void installInterruptHandlers()
{
  std::signal(SIGINT, recordInterrupt);
  std::signal(SIGTERM, recordInterrupt);
}

/// @return the signal number once SIGINT or SIGTERM came, otherwise 0.
inline int interruptSignal()
{
  return g_interrupt_signal;
}

/// @return the exit status of an interrupted run: 128 + the signal number (130, 143), as a shell.
inline int interruptedExitStatus()
{
  return 128 + g_interrupt_signal;
}

/// @return the exit status after an error: interruptedExitStatus() when a signal came first (the
///         error may be its consequence), otherwise 1.
inline int errorExitStatus()
{
  return g_interrupt_signal ? interruptedExitStatus() : 1;
}

/// @return "SIGINT" or "SIGTERM", for messages.
inline const char* interruptName()
{
  return g_interrupt_signal == SIGINT ? "SIGINT" : "SIGTERM";
}

}  // namespace tools
}  // namespace msd_vo

#endif  // MSD_VO_TOOLS_INTERRUPTION_H
