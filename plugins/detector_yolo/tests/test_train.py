"""The training path end to end, offline: a tiny generated set, one epoch, a checkpoint that loads."""

from __future__ import annotations

import socket

from poel_detector_yolo.dataset import write_dataset
from poel_detector_yolo.train import train
from poel_detector_yolo.yolo import YoloDetector

from poel_core.records import Detection


def test_one_epoch_offline(tmp_path, pybullet, lend, monkeypatch):
    attempts = []
    real_connect = socket.socket.connect

    def guarded(self, address):
        if self.family in (socket.AF_INET, socket.AF_INET6):
            attempts.append(address)
            raise OSError("network access during training")
        return real_connect(self, address)

    monkeypatch.setattr(socket.socket, "connect", guarded)
    data = tmp_path / "data"
    meta = write_dataset(["pybullet"], 10, data, size=64, make_simulator=lend)
    assert meta["split"]["train"] == 9
    ship = tmp_path / "shipped.pt"
    best = train(data, epochs=1, imgsz=64, batch=4, out=tmp_path / "runs", name="tiny", verbose=False, ship_to=ship)
    assert best.exists() and ship.exists()
    assert ship.stat().st_size < 12e6  # optimizer state stripped: a few MB
    shipped = ship.read_bytes()
    for machine_path in (str(tmp_path), str(data)):
        assert machine_path.encode() not in shipped, f"shipped checkpoint names {machine_path}"
    assert str(tmp_path).encode() in best.read_bytes()  # ultralytics' own file does: ship() removed them
    import torch

    weights = [torch.load(p, map_location="cpu", weights_only=False)["model"].state_dict() for p in (best, ship)]
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])
    detector = YoloDetector(weights=ship)
    assert detector.imgsz == 64 and set(detector.names.values()) == set(meta["names"])
    pybullet.reset(seed=0)
    dets = detector.detect(pybullet.render(depth=True), simulator=pybullet)
    assert isinstance(dets, list) and all(isinstance(d, Detection) for d in dets)
    assert attempts == [], f"training tried to reach the network: {attempts}"
