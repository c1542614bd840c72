#include "dome/acquire/capture_run.h"

#include "dome/acquire/image_check.h"
#include "dome/acquire/sha256.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/progress.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace dome::acquire {

Rig captureRig(const DomeDescription& dome) {
  Rig rig = dome.rig;
  rig.images.pattern = "images/c{camera:03}/l{light:03}." + dome.extension;
  rig.images.encoding = dome.encoding;
  return rig;
}

CapturePlan planCapture(const DomeDescription& dome, const Manifest* done, const std::vector<int>& lights) {
  CapturePlan plan;
  std::vector<int> lightIds = lights;
  if (lightIds.empty())
    for (const Light& l : dome.rig.lights) lightIds.push_back(l.id);
  for (int light : lightIds) {
    dome.rig.light(light);  // InputError for an unknown id
    CapturePlanRound round;
    round.light = light;
    round.flashCamera = dome.cameraWithFlash(light);
    for (const Camera& c : dome.rig.cameras) {
      ++plan.totalPairs;
      if (done && done->has(c.id, light))
        ++plan.donePairs;
      else
        round.cameras.push_back(c.id);
    }
    if (round.flashCamera < 0)
      plan.problems.push_back("light " + std::to_string(light) + " is no camera's flash: its pairs cannot be taken");
    plan.remainingPairs += round.cameras.size();
    if (!round.cameras.empty()) {
      plan.expectedSeconds += dome.timing.arm + dome.timing.exposure + dome.timing.download;
      plan.rounds.push_back(std::move(round));
    }
  }
  return plan;
}

namespace {

std::string utcNow() {
  auto now = std::chrono::system_clock::now();
  std::time_t t = std::chrono::system_clock::to_time_t(now);
  int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return buffer;
}

// Settings recorded with every image (those the camera has).
const char* const kRecordedSettings[] = {"imageformat", "iso", "shutterspeed", "aperture", "exposurecompensation"};

struct Round {
  int index = 0;
  int light = 0;
  bool flash = false;    // this camera's flash fires in this round
  bool trigger = false;  // this camera is exposed (flash camera or a camera that needs the pair)
  bool keep = false;     // the image is wanted
};

enum class Outcome { Idle, Exposed, Failed, Down };

struct Pending {
  int round = 0, light = 0;
  bool keep = false;
  CameraFile file;
};

class Run;

struct Worker {
  Run* run = nullptr;
  const DomeCameraEntry* entry = nullptr;
  const Camera* camera = nullptr;
  std::unique_ptr<CameraDevice> device;
  std::string serial;
  std::map<std::string, std::string> snapshot;
  std::optional<bool> flashOn;  // known state of the flash widget
  bool down = false;

  std::mutex mutex;
  std::condition_variable wake;
  std::deque<Round> rounds;
  bool finishing = false;
  std::deque<Pending> pending;  // exposed, still on the card
  std::thread thread;

  void loop();
  void doRound(const Round& round);
  void downloadOne(const Pending& p);
  bool connectAndConfigure(std::string& why);
  bool recover(std::string& why);
  void setFlash(bool on);
  void goDown(const std::string& why);
};

class Run {
 public:
  Run(const DomeDescription& dome, const DeviceOpener& opener, const fs::path& folder, const CaptureRunOptions& options,
      Manifest& manifest, ProgressBar* bar)
      : dome(dome), opener(opener), folder(folder), options(options), manifest(manifest), bar(bar), rig(captureRig(dome)) {}

  const DomeDescription& dome;
  const DeviceOpener& opener;
  fs::path folder;
  const CaptureRunOptions& options;
  Manifest& manifest;
  ProgressBar* bar;
  Rig rig;

  // Round synchronisation between the coordinator and the workers.
  std::mutex sync;
  std::condition_variable changed;
  int released = -1, settled = -1;
  bool roundValid = true;
  int armed = 0, reported = 0;
  std::map<int, Outcome> outcomes;
  std::atomic<bool> abort{false};
  std::atomic<size_t> committed{0};

  std::mutex results;
  std::vector<MissingPair> missing;
  std::map<int, std::string> down;

  void message(const std::string& text) {
    if (options.onMessage) options.onMessage(text);
  }
  void addMissing(int camera, int light, const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(results);
      missing.push_back({camera, light, why});
    }
    advance(bar);
  }
  std::string downReason(int camera) {
    std::lock_guard<std::mutex> lock(results);
    auto it = down.find(camera);
    return it == down.end() ? std::string() : it->second;
  }
  // A failure that is not the camera's (the disk, a callback): stop the run and rethrow it.
  void fail(std::exception_ptr error) {
    std::lock_guard<std::mutex> lock(sync);
    if (!fatal) fatal = error;
    abort = true;
    changed.notify_all();
  }
  std::exception_ptr fatal;
  void reportArmed() {
    std::lock_guard<std::mutex> lock(sync);
    ++armed;
    changed.notify_all();
  }
  void reportOutcome(int camera, Outcome outcome) {
    std::lock_guard<std::mutex> lock(sync);
    outcomes[camera] = outcome;
    ++reported;
    changed.notify_all();
  }
  void commit(Worker& worker, const Pending& p, const std::string& bytes);
};

void Worker::goDown(const std::string& why) {
  if (down) return;
  down = true;
  {
    std::lock_guard<std::mutex> lock(run->results);
    run->down[camera->id] = why;
  }
  run->message("camera " + std::to_string(camera->id) + " is down: " + why);
  // Whatever is still on its card is lost to this run.
  for (const Pending& p : pending)
    if (p.keep) run->addMissing(camera->id, p.light, "camera down before download: " + why);
  pending.clear();
}

bool Worker::connectAndConfigure(std::string& why) {
  try {
    device->connect();
    serial = device->serial();
    if (!entry->serial.empty() && serial != entry->serial) {
      why = "port " + device->port() + " has serial \"" + serial + "\", the description says \"" + entry->serial + "\"";
      return false;
    }
    for (const auto& [widget, value] : run->dome.settingsFor(camera->id))
      if (!device->setConfig(widget, value))
        run->message("camera " + std::to_string(camera->id) + " has no setting '" + widget + "': left as it is");
    const FlashControl& flash = run->dome.flash;
    if (!flash.powerWidget.empty() && !device->setConfig(flash.powerWidget, flash.power))
      run->message("camera " + std::to_string(camera->id) + " has no flash power setting '" + flash.powerWidget + "'");
    snapshot.clear();
    for (const char* name : kRecordedSettings)
      if (auto value = device->getConfig(name)) snapshot[name] = *value;
    if (!flash.powerWidget.empty())
      if (auto value = device->getConfig(flash.powerWidget)) snapshot[flash.powerWidget] = *value;
    flashOn.reset();
    return true;
  } catch (const DeviceError& e) {
    why = e.what();
    return false;
  }
}

bool Worker::recover(std::string& why) {
  for (int attempt = 0; attempt < std::max(1, run->options.retries); ++attempt) {
    if (run->abort) return false;
    std::this_thread::sleep_for(std::chrono::duration<double>(run->options.retryDelaySeconds));
    device->disconnect();
    if (connectAndConfigure(why)) return true;
  }
  return false;
}

void Worker::setFlash(bool on) {
  if (flashOn == on) return;
  const FlashControl& flash = run->dome.flash;
  if (!device->setConfig(flash.widget, on ? flash.on : flash.off))
    throw DeviceError("has no flash widget '" + flash.widget + "'");
  flashOn = on;
}

void Worker::doRound(const Round& round) {
  const int id = camera->id;
  // Arm: this camera's flash on for its own light, off otherwise.
  if (!down) {
    for (int attempt = 0;; ++attempt) {
      try {
        setFlash(round.flash);
        break;
      } catch (const DeviceError& e) {
        std::string why = e.what();
        if (attempt >= run->options.retries || !recover(why)) {
          goDown(std::string("cannot switch its flash: ") + why);
          break;
        }
      }
    }
  }
  run->reportArmed();
  {
    std::unique_lock<std::mutex> lock(run->sync);
    run->changed.wait(lock, [&] { return run->released >= round.index || run->abort; });
  }
  Outcome outcome = Outcome::Idle;
  if (down) {
    outcome = Outcome::Down;
  } else if (round.trigger && !run->abort) {
    try {
      device->triggerCapture();
      CameraFile file = device->waitForFileAdded(run->options.fileTimeoutSeconds);
      pending.push_back({round.index, round.light, round.keep, file});
      outcome = Outcome::Exposed;
    } catch (const DeviceError& e) {
      std::string why = e.what();
      run->message("camera " + std::to_string(id) + ", light " + std::to_string(round.light) + ": " + why);
      outcome = recover(why) ? Outcome::Failed : Outcome::Down;
      if (outcome == Outcome::Down) goDown(why);
    }
  }
  run->reportOutcome(id, outcome);
  // Downloads wait until the round is settled: if the flash camera failed,
  // every exposure of the round is void.
  std::unique_lock<std::mutex> lock(run->sync);
  run->changed.wait(lock, [&] { return run->settled >= round.index || run->abort; });
  if (!run->roundValid)
    for (Pending& p : pending)
      if (p.round == round.index) p.keep = false;
}

void Worker::downloadOne(const Pending& p) {
  const int id = camera->id;
  std::string lastError;
  if (p.keep) {
    for (int attempt = 0; attempt <= run->options.retries && !run->abort; ++attempt) {
      try {
        std::string bytes = device->download(p.file);
        run->commit(*this, p, bytes);
        lastError.clear();
        break;
      } catch (const CorruptImage& e) {
        lastError = e.what();
        run->message("camera " + std::to_string(id) + ", light " + std::to_string(p.light) + ": " + lastError +
                     "; downloading again");
      } catch (const DeviceError& e) {
        lastError = e.what();
        if (!recover(lastError)) {
          run->addMissing(id, p.light, "download failed: " + lastError);
          goDown(lastError);
          return;
        }
      }
    }
    if (run->abort) return;
    if (!lastError.empty()) run->addMissing(id, p.light, "download failed: " + lastError);
  }
  if (run->options.deleteFromCard) {
    try {
      device->deleteFile(p.file);
    } catch (const DeviceError& e) {
      run->message("camera " + std::to_string(id) + ": could not delete " + p.file.path() + ": " + e.what());
    }
  }
}

void Worker::loop() {
  for (;;) {
    Round round;
    bool haveRound = false;
    {
      std::unique_lock<std::mutex> lock(mutex);
      wake.wait(lock, [&] { return !rounds.empty() || !pending.empty() || finishing || run->abort; });
      if (run->abort) return;
      if (!rounds.empty()) {
        round = rounds.front();
        rounds.pop_front();
        haveRound = true;
      } else if (pending.empty() && finishing) {
        return;
      }
    }
    try {
      if (haveRound) {
        doRound(round);  // triggers come before downloads: downloads fill the gaps between lights
      } else if (!pending.empty()) {
        Pending p = pending.front();
        pending.pop_front();
        if (!down) downloadOne(p);
      }
    } catch (...) {
      run->fail(std::current_exception());
      return;
    }
  }
}

void Run::commit(Worker& worker, const Pending& p, const std::string& bytes) {
  const int id = worker.camera->id;
  fs::path relative = expandImagePattern(rig.images.pattern, id, p.light);
  fs::path path = folder / relative;
  fs::create_directories(path.parent_path());
  fs::path partial = partialPathFor(path);
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error(partial.string() + ": write failed");
  }
  if (options.verifyImages) {
    std::string problem = imageProblem(partial, worker.camera->width, worker.camera->height);
    if (!problem.empty()) {
      std::error_code ignored;
      fs::remove(partial, ignored);
      throw CorruptImage("downloaded " + p.file.path() + " is not a valid image: " + problem);
    }
  }
  ManifestEntry entry;
  entry.camera = id;
  entry.light = p.light;
  entry.file = relative.generic_string();
  entry.sha256 = sha256Hex(bytes);
  entry.bytes = bytes.size();
  entry.time = utcNow();
  entry.serial = worker.serial;
  entry.settings = worker.snapshot;
  // Durable before it is journalled: after a power loss a journalled pair
  // always has its file on disk.
  commitPartialDurably(partial, path);
  manifest.record(entry);
  size_t count = ++committed;
  advance(bar);
  if (options.onImage) options.onImage({id, p.light, path, entry});
  if (options.compactEvery && count % options.compactEvery == 0 && !abort) manifest.compact();
  if (options.stopAfterPairs && count >= options.stopAfterPairs) {
    std::lock_guard<std::mutex> lock(sync);
    abort = true;
    changed.notify_all();
  }
}

// Files complete on disk but not journalled (killed between rename and
// journal): keep them if they decode, so the pair is not taken again.
size_t recoverOrphans(const Rig& rig, const fs::path& folder, Manifest& manifest) {
  size_t recovered = 0;
  if (fs::is_directory(folder / "images"))
    for (const auto& item : fs::recursive_directory_iterator(folder / "images"))
      if (item.is_regular_file() && item.path().filename().string().find(".partial-") != std::string::npos)
        fs::remove(item.path());  // an unfinished write
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights) {
      if (manifest.has(c.id, l.id)) continue;
      fs::path relative = expandImagePattern(rig.images.pattern, c.id, l.id);
      fs::path path = folder / relative;
      if (!fs::exists(path)) continue;
      if (!imageProblem(path, c.width, c.height).empty()) {
        fs::remove(path);
        continue;
      }
      std::string bytes = readFile(path);
      ManifestEntry entry;
      entry.camera = c.id;
      entry.light = l.id;
      entry.file = relative.generic_string();
      entry.sha256 = sha256Hex(bytes);
      entry.bytes = bytes.size();
      entry.time = utcNow();
      entry.recovered = true;
      manifest.record(entry);
      ++recovered;
    }
  return recovered;
}

void checkResumable(const fs::path& folder, const Rig& rig) {
  Capture existing = readCapture(folder, {false});
  auto ids = [](const auto& items) {
    std::vector<int> out;
    for (const auto& item : items) out.push_back(item.id);
    return out;
  };
  if (ids(existing.rig.cameras) != ids(rig.cameras) || ids(existing.rig.lights) != ids(rig.lights) ||
      existing.rig.images.pattern != rig.images.pattern)
    throw InputError((folder / "rig.json").string() +
                     ": the folder holds a capture of another rig (cameras, lights or image pattern differ)");
}

// One capture per folder at a time: two runs would both take every pair.
// flock on the folder itself (no lock file to leave behind); the kernel
// releases it when the run ends, however it ends.
class FolderLock {
 public:
  explicit FolderLock(const fs::path& folder) {
    fd_ = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd_ < 0) throw InputError(folder.string() + ": cannot open the capture folder");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw InputError(folder.string() + ": another capture is running on this folder; wait for it to end or capture into another folder");
    }
  }
  ~FolderLock() { ::close(fd_); }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace

CaptureReport runCapture(const DomeDescription& dome, const DeviceOpener& opener, const fs::path& folder,
                         const CaptureRunOptions& options) {
  auto start = Clock::now();
  Rig rig = captureRig(dome);
  fs::create_directories(folder);
  FolderLock lock(folder);
  if (fs::exists(folder / "rig.json"))
    checkResumable(folder, rig);
  else
    writeRig(folder, rig, {{"acquisition", {{"tool", "dome-acquire"}, {"dome", dome.file.string()}}}});
  fs::create_directories(folder / "images");

  CaptureReport report;
  Manifest manifest(folder);
  report.recovered = recoverOrphans(rig, folder, manifest);
  CapturePlan plan = planCapture(dome, &manifest, options.lights);
  report.alreadyDone = plan.donePairs;
  report.planned = plan.remainingPairs;

  ProgressBar progress("capture", plan.remainingPairs, options.quiet);
  Run run(dome, opener, folder, options, manifest, &progress);

  std::vector<std::unique_ptr<Worker>> workers;
  std::map<int, Worker*> byId;
  for (const Camera& c : rig.cameras) {
    auto w = std::make_unique<Worker>();
    w->run = &run;
    w->camera = &c;
    w->entry = &dome.camera(c.id);
    byId[c.id] = w.get();
    workers.push_back(std::move(w));
  }
  if (plan.remainingPairs > 0) {
    // Open every camera in parallel (each may take seconds over USB).
    std::vector<std::thread> openers;
    for (auto& w : workers)
      openers.emplace_back([&run, &opener, worker = w.get()] {
        std::string why;
        try {
          worker->device = opener(*worker->entry);
        } catch (const std::exception& e) {
          why = e.what();
        }
        if (!worker->device || (!worker->connectAndConfigure(why) && !worker->recover(why)))
          worker->goDown("cannot open: " + why);
      });
    for (auto& t : openers) t.join();
    for (auto& w : workers) w->thread = std::thread([worker = w.get()] { worker->loop(); });
  }

  int roundIndex = 0;
  for (const CapturePlanRound& planned : plan.rounds) {
    if (run.abort) break;
    std::set<int> need(planned.cameras.begin(), planned.cameras.end());
    std::string why = "light " + std::to_string(planned.light) + " is no camera's flash";
    for (int attempt = 0; attempt <= options.retries && !need.empty() && !run.abort; ++attempt) {
      Worker* flash = planned.flashCamera >= 0 ? byId[planned.flashCamera] : nullptr;
      if (!flash) break;
      if (flash->down) {
        why = "camera " + std::to_string(planned.flashCamera) + ", whose flash is light " +
              std::to_string(planned.light) + ", is down";
        break;
      }
      {
        std::lock_guard<std::mutex> lock(run.sync);
        run.armed = run.reported = 0;
        run.outcomes.clear();
      }
      for (auto& w : workers) {
        int id = w->camera->id;
        Round r{roundIndex, planned.light, id == planned.flashCamera,
                id == planned.flashCamera || need.count(id) > 0, need.count(id) > 0};
        std::lock_guard<std::mutex> lock(w->mutex);
        w->rounds.push_back(r);
        w->wake.notify_all();
      }
      const int count = int(workers.size());
      std::unique_lock<std::mutex> lock(run.sync);
      run.changed.wait(lock, [&] { return run.armed == count || run.abort; });
      run.released = roundIndex;  // every flash is set: trigger all together
      run.changed.notify_all();
      run.changed.wait(lock, [&] { return run.reported == count || run.abort; });
      bool flashFired = run.outcomes[planned.flashCamera] == Outcome::Exposed;
      run.roundValid = flashFired;
      run.settled = roundIndex;
      run.changed.notify_all();
      std::set<int> again, wentDown;
      for (int id : need) {
        Outcome o = run.outcomes[id];
        if (o == Outcome::Down) wentDown.insert(id);
        if (o == Outcome::Failed || (o == Outcome::Exposed && !flashFired)) again.insert(id);
      }
      lock.unlock();
      for (int id : wentDown) run.addMissing(id, planned.light, "camera down: " + run.downReason(id));
      why = flashFired ? "exposure failed " + std::to_string(options.retries + 1) + " times"
                       : "the flash of camera " + std::to_string(planned.flashCamera) + " did not fire";
      need = again;
      ++roundIndex;
    }
    if (!run.abort)
      for (int id : need) {
        Worker* w = byId[id];
        run.addMissing(id, planned.light, w->down ? "camera down: " + run.downReason(id) : why);
      }
  }

  for (auto& w : workers) {
    std::lock_guard<std::mutex> lock(w->mutex);
    w->finishing = true;
    w->wake.notify_all();
  }
  for (auto& w : workers)
    if (w->thread.joinable()) w->thread.join();
  for (auto& w : workers)
    if (w->device) w->device->disconnect();

  if (run.fatal) std::rethrow_exception(run.fatal);
  report.captured = run.committed;
  report.interrupted = run.abort;
  report.missing = run.missing;
  std::sort(report.missing.begin(), report.missing.end(),
            [](const MissingPair& a, const MissingPair& b) { return std::tie(a.light, a.camera) < std::tie(b.light, b.camera); });
  report.downCameras = run.down;
  if (!run.abort) {
    std::vector<int> downIds;
    for (const auto& [id, reason] : run.down) downIds.push_back(id);
    manifest.compact(report.missing, downIds);
    progress.finish();
  }
  report.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace dome::acquire
