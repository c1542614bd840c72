#include "dome/eval/pipeline_step.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <stdexcept>

namespace dome::eval {

std::filesystem::path currentExecutable() { return std::filesystem::read_symlink("/proc/self/exe"); }

StepResult runStep(const std::string& name, const std::filesystem::path& executable,
                   const std::vector<std::string>& args) {
  StepResult result;
  result.name = name;
  result.arguments = args;
  int pipeFds[2];
  if (pipe(pipeFds) != 0) throw std::runtime_error(name + ": cannot create a pipe");
  auto start = std::chrono::steady_clock::now();
  pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(name + ": cannot fork");
  if (pid == 0) {
    dup2(pipeFds[1], STDOUT_FILENO);
    close(pipeFds[0]);
    close(pipeFds[1]);
    std::vector<char*> argv;
    std::string exe = executable.string();
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    std::fprintf(stderr, "%s: cannot run %s: %s\n", name.c_str(), exe.c_str(), std::strerror(errno));
    _exit(127);
  }
  close(pipeFds[1]);
  std::string out;
  char buffer[65536];
  ssize_t n;
  while ((n = read(pipeFds[0], buffer, sizeof buffer)) > 0) out.append(buffer, size_t(n));
  close(pipeFds[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.cpuSeconds = double(usage.ru_utime.tv_sec) + usage.ru_utime.tv_usec * 1e-6 + double(usage.ru_stime.tv_sec) +
                      usage.ru_stime.tv_usec * 1e-6;
  result.peakMemoryMb = double(usage.ru_maxrss) / 1024.0;  // Linux reports kilobytes
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string command = executable.string();
    for (const auto& a : args) command += " " + a;
    throw std::runtime_error("step '" + name + "' failed (exit " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "): " + command);
  }
  result.text = out;
  result.output = nlohmann::json::parse(out, nullptr, false);
  if (result.output.is_discarded()) result.output = nullptr;
  return result;
}

}  // namespace dome::eval
