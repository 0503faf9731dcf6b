// Ctrl-C / SIGTERM handling shared by the offline programs: the handler only records the signal;
// each program polls it where stopping is safe, so that an interrupted run leaves either a
// complete output or none, and exits with 128 + the signal number (130, 143) like a shell.

#ifndef MSD_VO_TOOLS_INTERRUPTION_H
#define MSD_VO_TOOLS_INTERRUPTION_H

#include <csignal>
#include <cstdio>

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

/// @return "SIGINT" or "SIGTERM", for messages.
inline const char* interruptName()
{
  return g_interrupt_signal == SIGINT ? "SIGINT" : "SIGTERM";
}

/**
 * @brief The exit status of a program whose whole run (option parsing and opening the input
 *        included) came after installInterruptHandlers(), the first statement of its main().
 *
 * A run that failed after a signal came (a bad argument, an input that could not be read, an
 * early return) did not write its output: it exits 130 / 143 with a message saying so, as one
 * stopped in its main loop does (those print their own message and return interruptedExitStatus()).
 * A run that finished (0) stays 0: its output is complete.
 */
inline int finalExitStatus(int status)
{
  if (g_interrupt_signal == 0 || status == 0 || status == interruptedExitStatus())
    return status;
  std::fprintf(stderr, "error: interrupted by %s: nothing written\n", interruptName());
  return interruptedExitStatus();
}

/**
 * @brief The main() of every offline program: installs the handlers first of all, so that a
 *        Ctrl-C or SIGTERM at any moment of the run (option parsing and opening the input
 *        included) gives 130 / 143 and no output, then runs @p program and returns
 *        finalExitStatus() of its status. The program polls interruptSignal() where it can stop.
 */
inline int runInterruptible(int (*program)(int, char**), int argc, char** argv)
{
  installInterruptHandlers();
  return finalExitStatus(program(argc, argv));
}

}  // namespace tools
}  // namespace msd_vo

#endif  // MSD_VO_TOOLS_INTERRUPTION_H
