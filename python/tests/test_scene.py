"""The Rapier plant's scene export: `lyra run` writes scene.glb, which the Khronos glTF
validator accepts with no error or warning, with a node per body and the run's animation."""
import json
import pathlib
import struct
import subprocess
import tempfile

from conftest import LYRA, ROOT

VALIDATOR = ROOT / ".node" / "node_modules" / "gltf-validator"


def test_rapier_run_writes_a_valid_animated_gltf():
    text = (ROOT / "scenarios" / "rapier_flexible.toml").read_text().replace("duration = 300.0", "duration = 20.0", 1)
    with tempfile.TemporaryDirectory() as d:
        scenario = pathlib.Path(d) / "short.toml"
        scenario.write_text(text)
        out = pathlib.Path(d) / "out"
        subprocess.run([str(LYRA), "run", str(scenario), "--out", str(out)], check=True, capture_output=True)
        glb = (out / "scene.glb").read_bytes()
        magic, version, length = struct.unpack("<4sII", glb[:12])
        assert (magic, version, length) == (b"glTF", 2, len(glb))
        chunk_len, chunk_type = struct.unpack("<I4s", glb[12:20])
        doc = json.loads(glb[20:20 + chunk_len])
        names = [n["name"] for n in doc["nodes"]]
        assert names == ["bus", "platform", "wheel1", "wheel2", "wheel3"]
        # 20 s recorded every 10th 0.1 s sample: 21 frames, two channels per body.
        anim = doc["animations"][0]
        assert len(anim["channels"]) == 2 * len(names)
        assert doc["accessors"][anim["samplers"][0]["input"]]["count"] == 21
        script = (
            "const v=require(process.argv[1]);const fs=require('fs');"
            "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])))"
            ".then(r=>console.log(JSON.stringify({e:r.issues.numErrors,w:r.issues.numWarnings,m:r.issues.messages,a:r.info.animationCount})))"
        )
        r = subprocess.run(["node", "-e", script, str(VALIDATOR), str(out / "scene.glb")], check=True, capture_output=True, text=True)
        report = json.loads(r.stdout)
        assert report["e"] == 0 and report["w"] == 0, report["m"]
        assert report["a"] == 1
