"""A scripted run's WAV output opens with Python's wave module (which refuses
WAVE_FORMAT_EXTENSIBLE) and the report's outputs.audio names it.

Run: python3 wav_python_check.py PATH_TO_SHADOWBENCH
"""
import json
import os
import subprocess
import sys
import tempfile
import wave


def main():
    binary = sys.argv[1]
    with tempfile.TemporaryDirectory(prefix="sb_wav_py_") as d:
        wav_path, report_path = os.path.join(d, "tone.wav"), os.path.join(d, "r.json")
        run = subprocess.run([binary, "--headless", "--object", "flat_torus", "--ticks", "300", "--device", "simulated",
                              "--sonifier", "depth_tone", "--audio-out", wav_path, "--report", report_path],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
        if run.returncode != 0:
            sys.exit(f"shadowbench failed ({run.returncode}):\n{run.stdout}")
        with wave.open(wav_path, "rb") as w:  # raises wave.Error on format tag 0xFFFE
            if w.getsampwidth() != 2 or w.getnframes() == 0:
                sys.exit(f"{wav_path}: {w.getsampwidth()} bytes a sample, {w.getnframes()} frames")
            print(f"{wav_path}: {w.getnchannels()} channels, {w.getframerate()} Hz, {w.getnframes()} frames")
        with open(report_path) as f:
            audio = json.load(f)["outputs"]["audio"]
        if audio != wav_path:
            sys.exit(f"report outputs.audio is {audio!r}, not {wav_path!r}")


if __name__ == "__main__":
    main()
