"""The tick record (zmpwalk.engine.record) and the harness helpers it shares with stand."""

import io

import pytest

from zmpwalk.engine.harness import ProgressBar, push_record
from zmpwalk.engine.record import COL, ENGINE_COLUMNS, LOG_COLUMNS, TRUTH_COLUMNS, TickRecord
from zmpwalk.engine.runlog import RunLog, read_log

# log.csv's header is a contract (users' scripts read it): the record keeps these columns, in
# this order, at the start of the header; new columns are appended
CONTRACT_HEADER = (
    "t,phase,step,zmp_ref_x,zmp_ref_y,zmp_true_x,zmp_true_y,zmp_meas_x,zmp_meas_y,zmp_est_x,"
    "zmp_est_y,com_true_x,com_true_y,com_true_z,com_enc_x,com_enc_y,com_est_x,com_est_y,"
    "com_cmd_x,com_cmd_y,jerk_x,jerk_y,bias_est_x,bias_est_y,foot_left_x,foot_left_y,"
    "foot_right_x,foot_right_y,load_left,load_right,torso_z,torso_tilt,controller_us,tick_us,"
    "qp_active,qp_status,ik_clipped,plan_left_x,plan_left_y,plan_right_x,plan_right_y,t_truth,"
    "force_left_z,force_right_z,zmp_outside,zmp_outside_m,zmp_ref_feet_x,zmp_ref_feet_y,"
    "bias_true_x,bias_true_y"
    # odometry, command and torso pose (appended, so that the columns before keep their places)
    ",odom_x,odom_y,odom_yaw,cmd_vx,cmd_vy,cmd_wz,torso_x,torso_y,torso_yaw"
)


def test_the_record_fields_are_the_log_header_contract():
    contract = CONTRACT_HEADER.split(",")
    assert list(LOG_COLUMNS[: len(contract)]) == contract  # kept in place; more may follow
    assert set(ENGINE_COLUMNS) | set(TRUTH_COLUMNS) == set(LOG_COLUMNS)
    assert not set(ENGINE_COLUMNS) & set(TRUTH_COLUMNS)
    assert "zmp_meas_x" in ENGINE_COLUMNS and "zmp_true_x" in TRUTH_COLUMNS


def test_column_names_are_checked():
    assert COL.zmp_true_x == "zmp_true_x" and COL.axis("bias_est", "y") == "bias_est_y"
    with pytest.raises(AttributeError, match="zmp_tru_x"):
        _ = COL.zmp_tru_x


def test_runlog_writes_a_record_by_its_fields(tmp_path):
    rec = TickRecord(t=0.5, phase=1, step=3, qp_status="optimal", jerk_x=1.25)
    with RunLog(tmp_path / "log.csv", LOG_COLUMNS) as log:
        log.append(rec)
    back = read_log(tmp_path / "log.csv")
    assert tuple(back) == LOG_COLUMNS
    assert back["t"][0] == 0.5 and back["step"][0] == 3 and back["jerk_x"][0] == 1.25
    assert back["qp_status"][0] == "optimal"


class _Broken(io.StringIO):
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")


def test_a_failing_progress_stream_switches_the_bar_off(capsys):
    bar = ProgressBar(100, "walk", _Broken(), enabled=True)
    for k in range(1, 101):
        bar.update(k, f"tick {k}")  # must not raise
    bar.close()
    assert capsys.readouterr().err.count("progress bar switched off") == 1


def test_push_record_format():
    from zmpwalk.nao.disturbances import parse_push

    assert push_record(parse_push("1,2,3,inf")) == {
        "start_s": 1.0, "duration_s": "inf", "force_n": [2.0, 3.0, 0.0]
    }  # fmt: skip


def test_a_background_log_writes_what_a_plain_one_writes(tmp_path):
    from zmpwalk.engine.runlog import BackgroundRunLog, RunLog, read_log

    rows = [{"a": float(i), "b": 0.5 * i} for i in range(500)]
    for kind, name in ((RunLog, "plain.csv"), (BackgroundRunLog, "thread.csv")):
        with kind(tmp_path / name, ("a", "b")) as log:
            for r in rows:
                log.append(r)
            assert log.rows == len(rows)
    assert (tmp_path / "plain.csv").read_text() == (tmp_path / "thread.csv").read_text()
    assert len(read_log(tmp_path / "thread.csv")["a"]) == 500


def test_a_background_log_raises_a_write_error_in_the_loop(tmp_path):
    import pytest

    from zmpwalk.engine.runlog import BackgroundRunLog

    log = BackgroundRunLog(tmp_path / "x.csv", ("a",))
    log.append({"nope": 1.0})  # an unknown column: the writer thread fails on it
    with pytest.raises(ValueError, match="unknown column"):
        log.close()
