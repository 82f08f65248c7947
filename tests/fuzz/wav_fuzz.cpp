// libFuzzer entry for the WAV reader (wav_file.h: the sounds sonifiers load with
// IAudio::load_sound): any bytes must give whole frames of samples or a "NAME: reason"
// error, never a crash, a sanitizer report or a read past the bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "wav_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  sb::audio::WavData wav;
  std::string error;
  if (!sb::audio::parse_wav(data, size, "fuzz.wav", &wav, &error)) {
    if (error.rfind("fuzz.wav: ", 0) != 0) std::abort();
    return 0;
  }
  if (wav.channels == 0 || wav.samples.size() % wav.channels != 0 || wav.samples.size() > size) std::abort();
  float sum = 0;
  for (size_t i = 0; i < wav.frames(); ++i) sum += wav.mono(i);  // every frame readable
  (void)sum;
  return 0;
}
