// BVH benchmarks on the largest shared capture files (../shared/data/mocap, never copied here).
//
//   ParseBvh/tandem/<file>   ParseBvh on the file's bytes in memory            MB/s
//   ParseBvh/assimp/<file>   assimp's BVH importer on the same bytes, no post-processing
//   ReadBvh/tandem/<file>    ReadBvh from disk (page cache warm): open, read, parse
//   FormatBvh/tandem/<file>  FormatBvh of the parsed clip               MB/s of BVH text written
//   ForwardKinematicsClip/<file>  world transforms of every joint in every frame      frames/s
//
// The files are picked at run time (the 3 largest; --files=N changes the count), so the
// benchmarks are registered by hand rather than with BENCHMARK().
#include <assimp/scene.h>
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "mocap_data.h"
#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"

namespace {

namespace fs = std::filesystem;

struct Input {
  fs::path path;
  std::string name;   // file stem, for benchmark names
  std::string bytes;  // the whole file
};

std::vector<Input>& Inputs() {
  static std::vector<Input> inputs;
  return inputs;
}

// The `count` largest .bvh files of the shared folder, largest first.
std::vector<Input> LargestFiles(int count) {
  std::vector<fs::path> files = tandem::testing::MocapFiles();
  std::stable_sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return fs::file_size(a) > fs::file_size(b);
  });
  files.resize(std::min<std::size_t>(files.size(), static_cast<std::size_t>(count)));
  std::vector<Input> inputs;
  for (const fs::path& path : files) {
    auto bytes = tandem::io::ReadFile(path, std::size_t{1} << 30);
    if (!bytes) {
      std::fprintf(stderr, "bvh_bench: %s\n", bytes.error().message().c_str());
      std::exit(1);
    }
    inputs.push_back({path, path.stem().string(), std::move(*bytes)});
  }
  return inputs;
}

void SetLabel(benchmark::State& state, const Input& input) {
  state.SetLabel(fmt::format("{:.2f} MB", static_cast<double>(input.bytes.size()) / 1e6));
}

void BM_ParseTandem(benchmark::State& state, const Input* input) {
  for (auto _ : state) {
    auto clip = tandem::io::ParseBvh(input->bytes, input->name);
    if (!clip) {
      state.SkipWithError(clip.error().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(clip->motion.rotations.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(input->bytes.size()));
  SetLabel(state, *input);
}

// assimp's BVH loader keeps the joints of the previous file when an Importer is reused (its
// mNodes is never cleared), so every iteration gets a fresh Importer, built and destroyed outside
// the timed region; freeing the scene is timed, as destroying our clip is.
const aiScene* ReadWithAssimp(Assimp::Importer& importer, const Input& input) {
  // flags 0: no post-processing, so this is assimp's BVH parse and scene build only
  return importer.ReadFileFromMemory(input.bytes.data(), input.bytes.size(), 0, "bvh");
}

void BM_ParseAssimp(benchmark::State& state, const Input* input) {
  {
    Assimp::Importer importer;
    const aiScene* check = ReadWithAssimp(importer, *input);
    if (!check || check->mNumAnimations != 1 || check->mAnimations[0]->mNumChannels == 0) {
      const std::string why = fmt::format("assimp cannot read {}: {}", input->name,
                                          check ? "no animation" : importer.GetErrorString());
      state.SkipWithError(why.c_str());
      return;
    }
  }
  std::optional<Assimp::Importer> importer;
  for (auto _ : state) {
    state.PauseTiming();
    importer.emplace();
    state.ResumeTiming();
    const aiScene* scene = ReadWithAssimp(*importer, *input);
    if (!scene) {
      state.SkipWithError(importer->GetErrorString());
      return;
    }
    benchmark::DoNotOptimize(scene->mAnimations);
    importer->FreeScene();
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(input->bytes.size()));
  SetLabel(state, *input);
}

void BM_ReadTandem(benchmark::State& state, const Input* input) {
  for (auto _ : state) {
    auto clip = tandem::io::ReadBvh(input->path);
    if (!clip) {
      state.SkipWithError(clip.error().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(clip->motion.rotations.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(input->bytes.size()));
  SetLabel(state, *input);
}

void BM_FormatTandem(benchmark::State& state, const Input* input) {
  auto clip = tandem::io::ParseBvh(input->bytes, input->name);
  if (!clip) {
    state.SkipWithError(clip.error().message().c_str());
    return;
  }
  std::size_t written = 0;
  for (auto _ : state) {
    auto text = tandem::io::FormatBvh(clip->motion);
    if (!text) {
      state.SkipWithError(text.error().message().c_str());
      return;
    }
    written = text->size();
    benchmark::DoNotOptimize(text->data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(written));
  state.SetLabel(fmt::format("{:.2f} MB written", static_cast<double>(written) / 1e6));
}

void BM_ForwardKinematicsClip(benchmark::State& state, const Input* input) {
  auto clip = tandem::io::ParseBvh(input->bytes, input->name);
  if (!clip) {
    state.SkipWithError(clip.error().message().c_str());
    return;
  }
  const tandem::anim::Motion& motion = clip->motion;
  for (auto _ : state) {
    std::vector<tandem::Transform> world = tandem::anim::ForwardKinematicsClip(motion);
    benchmark::DoNotOptimize(world.data());
  }
  state.SetItemsProcessed(state.iterations() * motion.num_frames);
  state.SetLabel(fmt::format("{} frames x {} joints", motion.num_frames, motion.num_joints()));
}

}  // namespace

int main(int argc, char** argv) {
  // our own flag first: --files=N (default 3)
  int count = 3;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--files=", 8) == 0) {
      count = std::max(1, std::atoi(argv[i] + 8));
    } else {
      args.push_back(argv[i]);
    }
  }
  int args_count = static_cast<int>(args.size());
  benchmark::Initialize(&args_count, args.data());
  if (benchmark::ReportUnrecognizedArguments(args_count, args.data())) return 1;

  Inputs() = LargestFiles(count);
  for (const Input& input : Inputs()) {
    const Input* in = &input;
    benchmark::RegisterBenchmark(("ParseBvh/tandem/" + in->name).c_str(), BM_ParseTandem, in)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("ParseBvh/assimp/" + in->name).c_str(), BM_ParseAssimp, in)
        ->Unit(benchmark::kMillisecond);
  }
  for (const Input& input : Inputs()) {
    const Input* in = &input;
    benchmark::RegisterBenchmark(("ReadBvh/tandem/" + in->name).c_str(), BM_ReadTandem, in)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("FormatBvh/tandem/" + in->name).c_str(), BM_FormatTandem, in)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("ForwardKinematicsClip/" + in->name).c_str(),
                                 BM_ForwardKinematicsClip, in)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
