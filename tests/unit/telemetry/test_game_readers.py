"""The game readers (issue 27) on datagrams built from each format's layout (docs/game_formats.md) for a
known motion: a car accelerating along its x axis, turning left, braking down a slope. Each must give
the seed frame's signs (x forward, y left, z up; f_z = +9.81 at rest; pitch nose down +, yaw nose
left +), every reader the same sign in a left turn (Codemasters included), bad traffic counted, and a
capture replayed the Stream of the datagrams as they arrived on loopback."""
from __future__ import annotations

import socket
import struct
import threading
import time

import numpy as np
import pytest

from hil.errors import TelemetryError
from hil.telemetry import assetto_corsa, f1_udp, game_capture, games
from hil.telemetry.lap_names import GAME_NAMES
from hil.telemetry.laps import load_lap

from game_datagrams import (BUILDERS, FORZA_POSITION, AssettoCorsaGame, G, ac_packets, beamng_packets, f1_packets,
                            forza_packets)

def _mid(stream):
    """The middle half of a stream's samples (away from the ends' one-sided differences)."""
    n = len(stream)
    return slice(n // 4, 3 * n // 4)


def test_every_game_the_bench_names_has_a_reader():
    assert set(GAME_NAMES) == set(games.GAMES) == set(BUILDERS)


@pytest.mark.parametrize("game", sorted(BUILDERS))
def test_accelerating_along_x_is_positive_fx_and_gravity_is_up(game):
    s = games.decode(game, BUILDERS[game]("accelerate"), game)
    m = _mid(s)
    assert np.median(s.f_mps2[m, 0]) == pytest.approx(2.0, abs=0.2)
    assert np.median(s.f_mps2[m, 2]) == pytest.approx(G, abs=0.2)
    assert np.max(np.abs(s.f_mps2[m, 1])) < 0.2


@pytest.mark.parametrize("game", sorted(BUILDERS))
def test_a_left_turn_is_positive_lateral_force_and_yaw_to_the_left(game):
    s = games.decode(game, BUILDERS[game]("left"), game)
    m = _mid(s)
    assert np.median(s.f_mps2[m, 1]) == pytest.approx(10.0, abs=0.5)      # centripetal, to the left (y+)
    yaw = np.unwrap(s.angles_rad[:, 2])
    assert yaw[m][-1] - yaw[m][0] == pytest.approx(0.5 * (s.t_s[m][-1] - s.t_s[m][0]), rel=0.05)


@pytest.mark.parametrize("game", sorted(BUILDERS))
def test_braking_down_a_slope_is_negative_fx_and_pitch_nose_down(game):
    s = games.decode(game, BUILDERS[game]("brake-downhill"), game)
    m = _mid(s)
    assert np.median(s.angles_rad[m, 1]) == pytest.approx(0.1, abs=0.01)
    assert np.median(s.f_mps2[m, 0]) == pytest.approx(-3.0 - G * np.sin(0.1), abs=0.3)


@pytest.mark.parametrize("game", sorted(set(BUILDERS) - {"ac"}))
def test_a_road_banked_right_side_down_is_positive_roll_and_the_seat_pushing_left(game):
    """Not Assetto Corsa: its RTCarInfo has no orientation and its accG excludes gravity, so a bank is
    not in it (hil/telemetry/assetto_corsa.py; test_assetto_corsa_sees_no_bank)."""
    s = games.decode(game, BUILDERS[game]("bank"), game)
    m = _mid(s)
    assert np.median(s.angles_rad[m, 0]) == pytest.approx(0.1, abs=0.01)
    assert np.median(s.f_mps2[m, 1]) == pytest.approx(G * np.sin(0.1), abs=0.1)
    assert np.median(s.f_mps2[m, 2]) == pytest.approx(G * np.cos(0.1), abs=0.1)


def test_every_reader_gives_the_same_sign_of_lateral_force_and_roll_command_in_a_left_turn():
    from hil.cueing.shipped_modes import cueing_mode
    signs = {}
    for game, build in BUILDERS.items():
        s = games.decode(game, build("left"), game)
        res = cueing_mode("3dof").run(s)
        roll = res.pose[:, 1]
        signs[game] = (np.sign(np.median(s.f_mps2[_mid(s), 1])), np.sign(roll[np.argmax(np.abs(roll))]))
    assert len(set(signs.values())) == 1 and signs["codemasters"][0] > 0, signs


#: what each reader's packets say of the car's progress: (lap time, lap distance) sent?
TRAVEL_SENT = {"codemasters": (True, True), "f1": (True, True), "beamng": (False, False), "ac": (True, False),
               "forza": (True, False)}


@pytest.mark.parametrize("game", sorted(BUILDERS))
def test_every_reader_carries_the_speed_and_what_its_game_says_of_lap_time_and_distance(game):
    s = games.decode(game, BUILDERS[game]("accelerate"), game)
    m = _mid(s)
    speed, lap_time, distance = s.travel[:, 0], s.travel[:, 1], s.travel[:, 2]
    np.testing.assert_allclose(speed[m], 10.0 + 2.0 * s.t_s[m], atol=0.05)
    time_sent, distance_sent = TRAVEL_SENT[game]
    assert np.isfinite(lap_time).all() == time_sent and np.isnan(lap_time).all() != time_sent
    assert np.isfinite(distance).all() == distance_sent and np.isnan(distance).all() != distance_sent
    if time_sent:
        start = 61.0 if game == "ac" else 30.0
        np.testing.assert_allclose(lap_time[m] - lap_time[m][0], s.t_s[m] - s.t_s[m][0], atol=0.02)
        assert lap_time[0] == pytest.approx(start, abs=0.02)
    if distance_sent:
        run = 500.0 + 10.0 * s.t_s + s.t_s ** 2
        np.testing.assert_allclose(distance[m], run[m], atol=0.5)


def test_f1_every_year_reads_the_players_car_and_skips_other_packets():
    base = games.decode("f1", f1_packets("left", 2022), "f1")
    assert set(f1_udp.FORMATS) == {2018, 2019, 2020, 2021, 2022, 2023, 2024}
    for fmt in f1_udp.FORMATS:
        recs = f1_packets("left", fmt, player=5)
        other = bytearray(recs[0][1])
        other[f1_udp.FORMATS[fmt][1]] = 6                                   # a car telemetry packet
        s = games.decode("f1", [*recs[:10], (0.0, bytes(other[:500])), *recs[10:]], "f1")
        assert s.counts["other_packets"] == 1 and s.counts["rejected"] == 0
        np.testing.assert_allclose(s.f_mps2, base.f_mps2, atol=1e-3)


def _lap_data(recs):
    return [r for r in recs if r[1][f1_udp.FORMATS[f1_udp.header(r[1])][1]] == 2]


def test_f1_every_year_reads_the_players_lap_time_and_distance_from_its_lap_data():
    for fmt in f1_udp.FORMATS:
        recs = f1_packets("accelerate", fmt, player=5, lap_data=True)
        assert len(_lap_data(recs)) == len(recs) // 2 and len(_lap_data(recs)[0][1]) == f1_udp.LAPS[fmt][0]
        s = games.decode("f1", recs, "f1")
        assert s.counts["lap_data"] == len(recs) // 2 and s.counts["rejected"] == 0
        m = _mid(s)
        np.testing.assert_allclose(s.travel[m, 1], 30.0 + s.t_s[m], atol=0.02)
        np.testing.assert_allclose(s.travel[m, 2], 500.0 + 10.0 * s.t_s[m] + s.t_s[m] ** 2, atol=0.5)


def test_f1_lap_data_before_its_motion_packet_or_missing_for_a_while_is_read_by_its_session_time():
    recs = f1_packets("accelerate", lap_data=True)
    pairs = [recs[k:k + 2] for k in range(0, len(recs), 2)]
    swapped = [r for motion, lap in pairs for r in (lap, motion)]             # lap data first, same frame
    same = games.decode("f1", recs, "f1")
    np.testing.assert_array_equal(games.decode("f1", swapped, "f1").travel, same.travel)
    sparse = [r for k, (motion, lap) in enumerate(pairs) for r in ((motion, lap) if k % 6 == 0 else (motion,))]
    held = games.decode("f1", sparse, "f1")                                  # lap data at 10 Hz: held between
    assert held.counts["lap_data"] == len(pairs[::6])
    lag = (same.travel[:, 1] - held.travel[:, 1])[_mid(held)]               # held: behind by up to 0.1 s
    assert lag.min() > -1e-6 and 0.05 < lag.max() < 0.1 + 0.02


def test_a_broken_f1_lap_data_packet_is_rejected_and_counted():
    recs = f1_packets("accelerate", 2023, lap_data=True)
    lap = bytearray(recs[41][1])
    beyond = bytearray(lap)
    beyond[f1_udp.FORMATS[2023][3]] = 22
    s = games.decode("f1", recs[:40] + [(0.0, bytes(lap[:-1])), (0.0, bytes(beyond))] + recs[40:], "f1")
    assert s.counts["rejected"] == 2 and s.counts["lap_data"] == len(recs) // 2
    with pytest.raises(TelemetryError, match="no F1 motion packet .first rejected: datagram 1: a 1130-byte lap data"):
        games.decode("f1", [(0.0, bytes(lap[:-1]))], "f1")


def test_bad_traffic_is_counted_not_read():
    recs = f1_packets("left")
    bad = [(0.0, b"\x01"), (0.0, recs[5][1][:-1]), (0.0, struct.pack("<H", 1999) + recs[5][1][2:])]
    s = games.decode("f1", recs[:20] + bad + recs[20:] + recs[30:40], "f1")       # and 10 repeated (a pause)
    assert s.counts["rejected"] == 3 and s.counts["duplicates"] == 10
    b = beamng_packets("left")
    s = games.decode("beamng", b[:20] + [(b[20][0], b"BNG2" + b[20][1][4:]), (b[20][0], b[20][1][:40])] + b[20:]
                     + b[30:40], "beamng")
    assert s.counts["rejected"] == 2 and s.counts["duplicates"] == 10
    with pytest.raises(TelemetryError, match="no BeamNG MotionSim packet"):
        games.decode("beamng", [(0.0, b"junk")], "x")


def test_a_restart_is_a_new_segment_faded_in_not_a_jump():
    recs = f1_packets("accelerate")
    restarted = recs[:180] + f1_packets("left")        # the session time runs back from 103 s to 100 s
    s = games.decode("f1", restarted, "f1")
    assert s.counts["resets"] == 1 and s.counts["teleports"] == 0
    assert np.max(np.abs(np.diff(s.f_mps2[:, 1]))) < 2.0     # faded in: no 10 m/s^2 step in one sample


def test_a_beamng_pause_longer_than_a_gap_is_cut_out_and_counted():
    recs = beamng_packets(("accelerate", "accelerate"))
    paused = recs[:240] + [(t + 30.0, b) for t, b in recs[240:]]     # 30 s of silence after 4 s
    s = games.decode("beamng", paused, "beamng")
    assert s.counts["pauses"] == 1 and s.t_s[-1] < 9.0


def test_assetto_corsa_sees_no_bank():
    """RTCarInfo carries no orientation and accG excludes gravity: on a banked road the reader gives
    roll 0 and no lateral force (a limit of the format, said in hil/telemetry/assetto_corsa.py)."""
    s = games.decode("ac", ac_packets("bank"), "ac")
    m = _mid(s)
    assert np.max(np.abs(s.angles_rad[:, 0])) == 0.0
    assert np.max(np.abs(s.f_mps2[m, 1])) < 1e-3 and np.median(s.f_mps2[m, 2]) == pytest.approx(G, abs=1e-3)


def test_assetto_corsa_other_datagrams_restarts_and_new_laps():
    recs = ac_packets("left")
    other = [(0.0, bytes(408)), (0.0, bytes(212))]                      # a handshake response, an RTLap
    bad = [(0.0, b"b" + recs[5][1][1:]), (0.0, recs[5][1][:-4]), (0.0, b"\x00" * 12)]
    s = games.decode("ac", recs[:20] + other + bad + recs[20:] + recs[30:40], "ac")
    assert (s.counts["other_packets"], s.counts["rejected"], s.counts["duplicates"]) == (2, 3, 10)
    assert s.counts["resets"] == 0
    swapped = recs[:50] + [recs[51], recs[50]] + recs[52:]                # UDP delivered two out of order
    s = games.decode("ac", swapped, "ac")
    assert s.counts["out_of_order"] == 1 and s.counts["resets"] == 0
    later = [(t + recs[-1][0] + 1 / 60, d) for t, d in ac_packets("accelerate", lap_ms=0, laps=3)]
    lapped = games.decode("ac", recs + later, "ac")                     # a new lap: the lap time restarts
    assert lapped.counts["resets"] == 0
    restarted = [(t + recs[-1][0] + 1 / 60, d) for t, d in ac_packets("accelerate", lap_ms=0)]
    s = games.decode("ac", recs + restarted, "ac")                      # the same lap count: a restart
    assert s.counts["resets"] == 1 and np.max(np.abs(np.diff(s.f_mps2[:, 1]))) < 2.0


def test_assetto_corsa_reordered_at_the_lap_line_is_out_of_order_and_a_position_step_no_cliff():
    recs = ac_packets("left")
    lap_2_ms = 61_000 + int(round(recs[-1][0] * 1000)) + 17
    later = [(t + recs[-1][0] + 1 / 60, d) for t, d in ac_packets("left", lap_ms=0, laps=3, last_ms=lap_2_ms)]
    swapped = recs[:-1] + [later[0], recs[-1]] + later[1:]          # lap 2's last packet after lap 3's first
    s = games.decode("ac", swapped, "ac")
    assert (s.counts["out_of_order"], s.counts["resets"]) == (1, 0)
    stepped = []
    for k, (t, d) in enumerate(recs):                               # the car set down 1 m higher at 2 s
        b = bytearray(d)
        if k >= 120:
            struct.pack_into("<f", b, 320, struct.unpack_from("<f", b, 320)[0] + 1.0)
        stepped.append((t, bytes(b)))
    s = games.decode("ac", stepped, "ac")
    assert np.max(np.abs(s.angles_rad[:, 1])) <= assetto_corsa.MAX_SLOPE_RAD + 1e-12


def test_an_assetto_corsa_file_back_to_back_takes_its_time_from_the_lap_time(tmp_path):
    recs = ac_packets("left")
    n = len(recs)
    lap_2_ms = 61_000 + int(round(recs[-1][0] * 1000)) + 17             # lap 2 ends a packet after the last
    later = ac_packets("left", lap_ms=0, laps=3, last_ms=lap_2_ms)      # lap 3: its lastLap is lap 2's time
    path = tmp_path / "ac.bin"
    path.write_bytes(b"".join(d for _, d in recs + later))
    s = load_lap(path, game="ac")
    assert (s.counts["resets"], s.counts["pauses"], s.counts["gaps"]) == (0, 0, 0)
    assert s.t_s[-1] == pytest.approx(recs[-1][0] + 0.017 + later[-1][0], abs=0.021)   # the 10 ms grid
    path.write_bytes(b"".join(d for _, d in recs)[:-1])
    with pytest.raises(TelemetryError, match="not a whole number of 328-byte"):
        load_lap(path, game="ac")
    path.write_bytes(b"".join(d for _, d in recs[:n // 2]) + b"x" + recs[0][1][1:])
    with pytest.raises(TelemetryError, match=f"packet {n // 2 + 1} .*not an RTCarInfo"):
        load_lap(path, game="ac")


def test_assetto_corsa_live_handshakes_reads_and_dismisses_and_its_capture_replays_it(tmp_path):
    game = AssettoCorsaGame(ac_packets("left")[:120])
    game.start()
    stats: dict = {}
    got = games.receive_game("ac", game.port, 1.5, "the test", stats, lambda text: None)
    game.join(5.0)
    assert game.ops == [0, 1, 3]
    assert [d for _, d in got] == [d for _, d in game.packets]
    path = game_capture.write_capture(tmp_path / "ac.hilcap", "ac", game.port, got)
    _same(games.decode("ac", got, "live"), load_lap(path))

def test_assetto_corsa_that_does_not_answer_is_a_one_line_error_after_its_timeout(monkeypatch):
    monkeypatch.setattr(assetto_corsa, "HANDSHAKE_TIMEOUT_S", 0.3)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as silent:
        silent.bind(("127.0.0.1", 0))
        with pytest.raises(TelemetryError, match="sent no handshake response in 0.3 s"):
            load_lap(f"udp:{silent.getsockname()[1]}:1", game="ac")


def test_forza_every_packet_size_reads_the_same_motion_and_skips_menus():
    base = games.decode("forza", forza_packets("left", 232), "forza")
    for size in FORZA_POSITION:
        recs = forza_packets("left", size)
        menu = bytearray(recs[3][1])
        menu[0:4] = bytes(4)                                            # IsRaceOn 0
        s = games.decode("forza", recs[:10] + [(0.0, bytes(menu)), (0.0, recs[4][1][:-1])] + recs[10:], "forza")
        assert (s.counts["other_packets"], s.counts["rejected"], s.counts["teleports"]) == (1, 1, 0)
        np.testing.assert_allclose(s.f_mps2, base.f_mps2, atol=1e-4)
        np.testing.assert_allclose(s.angles_rad, base.angles_rad, atol=1e-6)


def test_forza_pause_teleport_and_files_back_to_back(tmp_path):
    recs = forza_packets(("accelerate", "accelerate"))
    head = bytearray(recs[240][1])
    ms = struct.unpack_from("<I", head, 4)[0]
    shifted = []
    for t, d in recs[240:]:                                              # 30 s of silence after 4 s
        b = bytearray(d)
        struct.pack_into("<I", b, 4, struct.unpack_from("<I", b, 4)[0] + 30_000)
        shifted.append((t, bytes(b)))
    s = games.decode("forza", recs[:240] + shifted, "forza")
    assert s.counts["pauses"] == 1 and s.t_s[-1] < 9.0 and ms > 0
    jumped = []
    for t, d in recs[240:]:                                              # the car put 500 m away
        b = bytearray(d)
        x = struct.unpack_from("<f", b, 244)[0]
        struct.pack_into("<f", b, 244, x + 500.0)
        jumped.append((t, bytes(b)))
    assert games.decode("forza", recs[:240] + jumped, "forza").counts["teleports"] == 1
    for size in FORZA_POSITION:
        path = tmp_path / f"forza{size}.bin"
        data = forza_packets("left", size)
        path.write_bytes(b"".join(d for _, d in data))
        _same(load_lap(path, game="forza"), games.decode("forza", data, "forza"))
    path.write_bytes(b"".join(d for _, d in forza_packets("left", 324))[:-1])
    with pytest.raises(TelemetryError, match="none of the Data Out packet sizes"):
        load_lap(path, game="forza")


def _send(port: int, records, gap_s: float = 0.002):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        for _, data in records:
            tx.sendto(data, ("127.0.0.1", port))
            time.sleep(gap_s)


def _same(a, b):
    for x, y in ((a.t_s, b.t_s), (a.f_mps2, b.f_mps2), (a.angles_rad, b.angles_rad), (a.travel, b.travel)):
        assert np.array_equal(x, y, equal_nan=True)


def test_a_capture_replays_the_stream_of_the_datagrams_as_they_arrived_on_loopback(tmp_path):
    """BeamNG's time is the arrival time: the capture keeps it, and its replay is the Stream of what arrived."""
    recs = beamng_packets("left")[:120]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        port = rx.getsockname()[1]
        sender = threading.Timer(0.2, _send, (port, recs))
        sender.start()
        got = game_capture.receive(2.0, port, sock=rx)
        sender.join()
    assert [d for _, d in got] == [d for _, d in recs]
    path = game_capture.write_capture(tmp_path / "lap.hilcap", "beamng", port, got)
    _same(games.decode("beamng", got, "live"), load_lap(path))


def test_the_live_f1_read_is_the_stream_of_its_capture(tmp_path):
    """Through load_lap('udp:PORT:SECONDS', game='f1'): the same datagrams, the same Stream as their capture."""
    recs = f1_packets("left", lap_data=True)[:240]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    sender = threading.Timer(0.5, _send, (port, recs))
    sender.start()
    live = load_lap(f"udp:{port}:2", game="f1")
    sender.join()
    path = game_capture.write_capture(tmp_path / "f1.hilcap", "f1", port, recs)
    _same(live, load_lap(path))
    assert live.counts["lap_data"] == 120 and np.isfinite(live.travel[:, 1:]).all()


def test_game_files_and_captures_refuse_what_they_cannot_read(tmp_path):
    with pytest.raises(TelemetryError, match="not one the bench reads"):
        load_lap("synthetic", game="rfactor")
    raw = tmp_path / "f1.bin"
    raw.write_bytes(b"".join(d for _, d in f1_packets("left")))
    assert len(load_lap(raw, game="f1")) > 100
    recs = f1_packets("left", lap_data=True)
    raw.write_bytes(b"".join(d for _, d in recs[1:]))                       # lap data first
    from_file = load_lap(raw, game="f1")
    np.testing.assert_array_equal(from_file.travel[5:], games.decode("f1", recs[1:], "f1").travel[5:])
    assert np.isfinite(from_file.travel[5:, 1:]).all()
    with pytest.raises(TelemetryError, match="an F1 2018..2024 packet, not Codemasters extradata: give --game f1"):
        load_lap(raw)
    (tmp_path / "b.bin").write_bytes(b"".join(d for _, d in beamng_packets("left")))
    with pytest.raises(TelemetryError, match="no time stamp"):
        load_lap(tmp_path / "b.bin", game="beamng")
    cap = game_capture.write_capture(tmp_path / "c.hilcap", "beamng", 4444, beamng_packets("left"))
    with pytest.raises(TelemetryError, match="a capture of beamng, not f1"):
        load_lap(cap, game="f1")
    for name, data, words in (("magic", b"NOTACAP\n{}\n", "not a capture"),
                              ("header", game_capture.MAGIC + b"{oops}\n", "capture header"),
                              ("trunc", cap.read_bytes()[:-7], "truncated datagram")):
        p = tmp_path / f"{name}.hilcap"
        p.write_bytes(data)
        with pytest.raises(TelemetryError, match=words):
            load_lap(p)


def test_a_file_of_f1_packets_names_the_packet_that_is_not_one(tmp_path):
    recs = [d for _, d in f1_packets("left", 2023)]
    telemetry = bytearray(recs[2])
    telemetry[f1_udp.FORMATS[2023][1]] = 6
    path = tmp_path / "f1.bin"
    for data, words in ((recs[0] + recs[1] + bytes(telemetry), "packet 3 \\(byte 2698\\): not a motion or lap data"),
                        (recs[0] + recs[1][:-1], "packet 2 \\(byte 1349\\): truncated, 1348 of the 1349 bytes"),
                        (recs[0] + b"\x07\xd0" + recs[1][2:], "packet 2 \\(byte 1349\\): packetFormat 53255")):
        path.write_bytes(data)
        with pytest.raises(TelemetryError, match=words):
            load_lap(path, game="f1")
    raw = tmp_path / "f1.f32le"
    raw.write_bytes(b"".join(recs))
    with pytest.raises(TelemetryError, match="an F1 2018..2024 packet, not Codemasters extradata: give --game f1"):
        load_lap(raw)
