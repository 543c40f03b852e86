#!/usr/bin/python3
"""Resubmission by jobscripts/run.slurm and sweep.slurm (jobscripts/thicken-job.sh).

    /usr/bin/python3 tests/regression/test_jobscripts.py

No SLURM is needed: stand-in `sbatch`, `scontrol` and `thicken` executables are put first
on PATH in a temporary directory. The stand-in scontrol answers `scontrol -o show job ID`
with a one-line record (partition long, account proj, time limit 2-00:00:00, ...) and logs
`scontrol requeue ID`; sbatch logs its arguments. A job is interrupted as SLURM does it:
SIGUSR1 to the batch shell, which passes it on to thicken; the stand-in thicken then leaves
<NAME>.chk.h5 and exits 75. Checked: a job that may not requeue itself is submitted again
with the original partition, account, time limit, QOS, job name, task and CPU counts and
memory, and --export=ALL; a requeueable job run by slurmstepd (a stand-in of that name)
requeues itself, and falls back to sbatch when the requeue is refused; without SLURM_JOB_ID
the old plain `sbatch run.slurm`; DRY_RUN=1 prints the command and runs nothing; the count
of resubmissions (RESUBMITS, SLURM_RESTART_COUNT) stops at MAX_RESUBMITS; a sweep task keeps
its --array index. Python standard library only. The temporary directory is removed on
success and kept (its path printed) on failure.
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
JOBSCRIPTS = os.path.join(SOURCE, "jobscripts")
JOB_ID = "4242"

# What `scontrol -o show job 4242` prints for the job: one line of KEY=VALUE words (abridged
# from a real record; the job name has a space on purpose).
RECORD = (
    "JobId=4242 JobName=long run UserId=alice(1000) GroupId=alice(1000) MCS_label=N/A "
    "Priority=4294901759 Nice=0 Account=proj QOS=high JobState=RUNNING Reason=None "
    "Dependency=(null) Requeue={requeue} Restarts=0 BatchFlag=1 Reboot=0 ExitCode=0:0 "
    "RunTime=00:00:05 TimeLimit=2-00:00:00 TimeMin=N/A SubmitTime=2026-01-01T10:00:00 "
    "EligibleTime=2026-01-01T10:00:00 Partition=long AllocNode:Sid=login1:777 "
    "ReqNodeList=(null) ExcNodeList=(null) NodeList=node07 BatchHost=node07 NumNodes=1 "
    "NumCPUs=4 NumTasks=2 CPUs/Task=2 ReqB:S:C:T=0:0:*:* TRES=cpu=4,mem=8G,node=1,billing=4 "
    "Socks/Node=* NtasksPerN:B:S:C=0:0:*:* CoreSpec=* MinCPUsNode=2 MinMemoryNode=8G "
    "MinTmpDiskNode=0 Features=(null) DelayBoot=00:00:00 OverSubscribe=OK Contiguous=0 "
    "Licenses=(null) Network=(null) Command=/home/alice/thicken/jobscripts/run.slurm "
    "WorkDir=/home/alice/runs StdErr=/home/alice/runs/long run-4242.out StdIn=/dev/null "
    "StdOut=/home/alice/runs/long run-4242.out Power="
)
KEPT = ["--job-name=long run", "--partition=long", "--account=proj", "--qos=high",
        "--time=2-00:00:00", "--ntasks=2", "--cpus-per-task=2", "--mem=8G", "--export=ALL"]

SBATCH = """#!/bin/bash
# stand-in sbatch: one line per call, each argument in brackets, then RESUBMITS
{ printf '[%s]' "$@"; echo " RESUBMITS=${RESUBMITS:-}"; } >> sbatch.log
exit "${FAKE_SBATCH_STATUS:-0}"
"""

SCONTROL = """#!/bin/bash
# stand-in scontrol: `-o show job ID` prints $FAKE_RECORD (nothing and status 1 when it is
# empty); `requeue ID` is logged and exits with $FAKE_REQUEUE_STATUS
echo "$*" >> scontrol.log
if [[ $1 == -o && $2 == show && $3 == job ]]; then
  [[ -n ${FAKE_RECORD:-} ]] || { echo "slurm_load_jobs error: Invalid job id specified" >&2; exit 1; }
  printf '%s\\n' "$FAKE_RECORD"
  exit 0
fi
if [[ $1 == requeue ]]; then
  exit "${FAKE_REQUEUE_STATUS:-0}"
fi
echo "stand-in scontrol: unexpected arguments: $*" >&2
exit 2
"""

# stand-in thicken: FAKE_THICKEN=wait waits for SIGUSR1, then leaves <NAME>.chk.h5 and exits
# 75 like the real one; =75 does that at once; otherwise it succeeds.
THICKEN = """#!/bin/bash
echo "$*" >> thicken.log
name=
while (($#)); do [[ $1 == -output ]] && name=$2; shift; done
case ${FAKE_THICKEN:-} in
  wait)
    trap 'kill $! 2>/dev/null; touch "$name.chk.h5"; exit 75' USR1
    sleep 30 &
    touch started
    wait
    exit 0 ;;
  75) touch "$name.chk.h5"; exit 75 ;;
esac
exit 0
"""

# stand-in slurmstepd: runs the jobscript as its child (as SLURM runs a batch script), so
# that the script's parent process is called slurmstepd; records the script's pid.
SLURMSTEPD = """#!/bin/bash
bash "$@" &
echo $! > batch.pid
wait $!
"""


def write_exe(path, text):
    with open(path, "w") as f:
        f.write(text)
    os.chmod(path, 0o755)


def read(path):
    try:
        with open(path) as f:
            return f.read()
    except FileNotFoundError:
        return ""


def sbatch_calls(tmp):
    """The logged sbatch calls: a list of (argument list, RESUBMITS value)."""
    calls = []
    for line in read(os.path.join(tmp, "sbatch.log")).splitlines():
        args, _, resubmits = line.rpartition(" RESUBMITS=")
        calls.append((args[1:-1].split("][") if args else [], resubmits))
    return calls


class JobscriptTest(unittest.TestCase):
    directories = {}  # test id -> its temporary directory (removed by main() if it passed)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="thicken_test_jobscripts_")
        JobscriptTest.directories[self.id()] = self.tmp
        self.bin = os.path.join(self.tmp, "bin")
        os.makedirs(self.bin)
        write_exe(os.path.join(self.bin, "sbatch"), SBATCH)
        write_exe(os.path.join(self.bin, "scontrol"), SCONTROL)
        write_exe(os.path.join(self.bin, "thicken"), THICKEN)
        write_exe(os.path.join(self.bin, "slurmstepd"), SLURMSTEPD)

    # -- helpers ----------------------------------------------------------------------

    def env(self, **extra):
        """The job's environment: stand-ins first on PATH, no SLURM variables unless given."""
        env = {k: v for k, v in os.environ.items()
               if not k.startswith(("SLURM_", "SBATCH_")) and k not in (
                   "RESUBMITS", "MAX_RESUBMITS", "DRY_RUN", "DRY_RUN_STATUS", "REQUEUE",
                   "NAME", "ARGS", "TABLE", "SCRIPT", "LAUNCH")}
        env.update({
            "PATH": self.bin + os.pathsep + env.get("PATH", "/usr/bin:/bin"),
            "THICKEN_HOME": SOURCE,
            "THICKEN": os.path.join(self.bin, "thicken"),
            "SLURM_SUBMIT_DIR": self.tmp,
        })
        env.update({k: str(v) for k, v in extra.items()})
        return env

    def record(self, requeue):
        return RECORD.format(requeue=1 if requeue else 0)

    def start(self, script, env, under_slurmstepd=False):
        """Start a jobscript in the temporary directory; returns (process, batch shell pid)."""
        path = os.path.join(JOBSCRIPTS, script)
        out = open(os.path.join(self.tmp, "job.out"), "ab")
        if under_slurmstepd:
            cmd = [os.path.join(self.bin, "slurmstepd"), path]
        else:
            cmd = ["bash", path]
        p = subprocess.Popen(cmd, cwd=self.tmp, env=env, stdout=out, stderr=subprocess.STDOUT)
        out.close()
        if not under_slurmstepd:
            return p, p.pid
        pid_file = os.path.join(self.tmp, "batch.pid")
        deadline = time.time() + 20
        while not read(pid_file).strip() and time.time() < deadline:
            time.sleep(0.02)
        return p, int(read(pid_file))

    def run_job(self, script="run.slurm", under_slurmstepd=False, interrupt=False, **env):
        """Run a jobscript to its end; with interrupt, SIGUSR1 to the batch shell once the
        stand-in thicken has started. Returns (exit status, the job's output)."""
        if interrupt:
            env.setdefault("FAKE_THICKEN", "wait")
        e = self.env(**env)
        p, batch_pid = self.start(script, e, under_slurmstepd)
        if interrupt:
            started = os.path.join(self.tmp, "started")
            deadline = time.time() + 20
            while not os.path.exists(started) and p.poll() is None and time.time() < deadline:
                time.sleep(0.02)
            self.assertTrue(os.path.exists(started), read(os.path.join(self.tmp, "job.out")))
            time.sleep(0.3)  # the batch shell sets its trap right after starting thicken
            os.kill(batch_pid, signal.SIGUSR1)
        try:
            status = p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            raise
        return status, read(os.path.join(self.tmp, "job.out"))

    def scontrol_calls(self):
        return read(os.path.join(self.tmp, "scontrol.log")).splitlines()

    def assert_keeps_options(self, args, out):
        for option in KEPT:
            self.assertIn(option, args, out)
        self.assertEqual(args[-1], os.path.join(JOBSCRIPTS, "run.slurm"), args)

    # -- tests ------------------------------------------------------------------------

    def test_scripts_parse(self):
        for name in ("run.slurm", "sweep.slurm", "thicken-job.sh"):
            p = subprocess.run(["bash", "-n", os.path.join(JOBSCRIPTS, name)],
                               capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, name + ": " + p.stderr)

    def test_interrupted_job_is_resubmitted_with_its_options(self):
        # Not requeueable (Requeue=0): sbatch again with the options scontrol reports.
        status, out = self.run_job(interrupt=True, SLURM_JOB_ID=JOB_ID, NAME="r1",
                                   ARGS="-stress 50", FAKE_RECORD=self.record(False))
        self.assertEqual(status, 0, out)
        self.assertTrue(os.path.exists(os.path.join(self.tmp, "r1.chk.h5")), out)
        calls = sbatch_calls(self.tmp)
        self.assertEqual(len(calls), 1, out)
        args, resubmits = calls[0]
        self.assert_keeps_options(args, out)
        self.assertEqual(resubmits, "1")
        self.assertIn(f"-o show job {JOB_ID}", self.scontrol_calls())
        self.assertFalse(any(c.startswith("requeue") for c in self.scontrol_calls()))
        # the next job (the same environment) continues from the checkpoint and is done
        status, out = self.run_job(SLURM_JOB_ID="4243", NAME="r1", ARGS="-stress 50",
                                   RESUBMITS="1", FAKE_RECORD=self.record(False))
        self.assertEqual(status, 0, out)
        self.assertIn("run -stress 50 -output r1 -restart r1.chk.h5",
                      read(os.path.join(self.tmp, "thicken.log")))
        self.assertEqual(len(sbatch_calls(self.tmp)), 1, "a finished run is not resubmitted")

    def test_requeueable_batch_job_requeues_itself(self):
        status, out = self.run_job(under_slurmstepd=True, interrupt=True, SLURM_JOB_ID=JOB_ID,
                                   NAME="r1", ARGS="-stress 50", FAKE_RECORD=self.record(True))
        self.assertEqual(status, 0, out)
        self.assertIn(f"requeue {JOB_ID}", self.scontrol_calls(), out)
        self.assertEqual(sbatch_calls(self.tmp), [], out)

    def test_refused_requeue_falls_back_to_sbatch(self):
        status, out = self.run_job(under_slurmstepd=True, SLURM_JOB_ID=JOB_ID, NAME="r1",
                                   FAKE_THICKEN="75", FAKE_REQUEUE_STATUS="1",
                                   FAKE_RECORD=self.record(True))
        self.assertEqual(status, 0, out)
        self.assertIn(f"requeue {JOB_ID}", self.scontrol_calls(), out)
        calls = sbatch_calls(self.tmp)
        self.assertEqual(len(calls), 1, out)
        self.assert_keeps_options(calls[0][0], out)

    def test_no_requeue_outside_the_batch_script_or_when_disabled(self):
        # The same requeueable job, but the script is not the job's batch script (started
        # by hand or by a test inside an allocation), or REQUEUE=no: sbatch with options.
        for under_slurmstepd, extra in ((False, {}), (True, {"REQUEUE": "no"})):
            for name in ("sbatch.log", "scontrol.log", "r1.chk.h5"):
                if os.path.exists(os.path.join(self.tmp, name)):
                    os.remove(os.path.join(self.tmp, name))
            status, out = self.run_job(under_slurmstepd=under_slurmstepd, SLURM_JOB_ID=JOB_ID,
                                       NAME="r1", FAKE_THICKEN="75",
                                       FAKE_RECORD=self.record(True), **extra)
            self.assertEqual(status, 0, out)
            self.assertFalse(any(c.startswith("requeue") for c in self.scontrol_calls()), out)
            calls = sbatch_calls(self.tmp)
            self.assertEqual(len(calls), 1, out)
            self.assert_keeps_options(calls[0][0], out)

    def test_without_slurm_job_id_plain_sbatch(self):
        status, out = self.run_job(NAME="r1", FAKE_THICKEN="75", FAKE_RECORD=self.record(True))
        self.assertEqual(status, 0, out)
        self.assertEqual(sbatch_calls(self.tmp), [([os.path.join(JOBSCRIPTS, "run.slurm")], "1")])
        self.assertEqual(self.scontrol_calls(), [], "no job to ask scontrol about")

    def test_unknown_job_plain_sbatch_with_a_warning(self):
        status, out = self.run_job(SLURM_JOB_ID=JOB_ID, NAME="r1", FAKE_THICKEN="75",
                                   FAKE_RECORD="")
        self.assertEqual(status, 0, out)
        self.assertEqual(sbatch_calls(self.tmp), [([os.path.join(JOBSCRIPTS, "run.slurm")], "1")])
        self.assertIn("not kept", out)

    def test_dry_run_prints_the_resubmission(self):
        status, out = self.run_job(SLURM_JOB_ID=JOB_ID, NAME="r9", ARGS="-stress 5",
                                   DRY_RUN="1", FAKE_RECORD=self.record(False))
        self.assertEqual(status, 0, out)
        self.assertIn("would run:", out)
        self.assertIn("run -stress 5 -output r9", out)
        line = [l for l in out.splitlines() if "would submit: sbatch" in l]
        self.assertEqual(len(line), 1, out)
        for option in ("--partition=long", "--account=proj", "--time=2-00:00:00",
                       "--qos=high", "--export=ALL", r"--job-name=long\ run"):
            self.assertIn(option, line[0])
        self.assertTrue(line[0].endswith("run.slurm"), line[0])
        self.assertEqual(read(os.path.join(self.tmp, "thicken.log")), "", "dry run ran thicken")
        self.assertEqual(sbatch_calls(self.tmp), [], "dry run submitted")
        # a job that could requeue itself says so, and does not
        status, out = self.run_job(under_slurmstepd=True, SLURM_JOB_ID=JOB_ID, NAME="r9",
                                   DRY_RUN="1", FAKE_RECORD=self.record(True))
        self.assertEqual(status, 0, out)
        self.assertIn(f"would requeue: scontrol requeue {JOB_ID}", out)
        self.assertFalse(any(c.startswith("requeue") for c in self.scontrol_calls()), out)
        self.assertEqual(sbatch_calls(self.tmp), [])

    def test_resubmissions_are_counted(self):
        # RESUBMITS (sbatch) and SLURM_RESTART_COUNT (requeue) both count against MAX_RESUBMITS.
        for extra in ({"RESUBMITS": "3"}, {"SLURM_RESTART_COUNT": "3"}):
            status, out = self.run_job(SLURM_JOB_ID=JOB_ID, NAME="r1", FAKE_THICKEN="75",
                                       MAX_RESUBMITS="3", FAKE_RECORD=self.record(False), **extra)
            self.assertEqual(status, 75, out)
            self.assertIn("MAX_RESUBMITS", out)
            self.assertEqual(sbatch_calls(self.tmp), [])
        status, out = self.run_job(SLURM_JOB_ID=JOB_ID, NAME="r1", FAKE_THICKEN="75",
                                   SLURM_RESTART_COUNT="2", FAKE_RECORD=self.record(False))
        self.assertEqual(status, 0, out)
        self.assertEqual(sbatch_calls(self.tmp)[0][1], "3")

    def test_failed_run_is_not_resubmitted(self):
        write_exe(os.path.join(self.bin, "thicken"), "#!/bin/bash\nexit 3\n")
        status, out = self.run_job(SLURM_JOB_ID=JOB_ID, NAME="r1", FAKE_RECORD=self.record(True))
        self.assertEqual(status, 3, out)
        self.assertEqual(sbatch_calls(self.tmp), [])
        self.assertEqual(self.scontrol_calls(), [])

    def test_sweep_task_keeps_its_index_and_options(self):
        with open(os.path.join(self.tmp, "table.txt"), "w") as f:
            f.write("# phi stress surface\n0.76 10 mu_r0.3\n\n0.78 20 textured\n")
        status, out = self.run_job(script="sweep.slurm", interrupt=True, SLURM_JOB_ID=JOB_ID,
                                   SLURM_ARRAY_TASK_ID="2", TABLE="table.txt",
                                   FAKE_RECORD=self.record(False))
        self.assertEqual(status, 0, out)
        self.assertTrue(os.path.exists(os.path.join(self.tmp,
                                                    "sweep_textured_phi0.78_s20.chk.h5")), out)
        calls = sbatch_calls(self.tmp)
        self.assertEqual(len(calls), 1, out)
        args = calls[0][0]
        for option in KEPT + ["--array=2"]:
            self.assertIn(option, args, out)
        self.assertEqual(args[-1], os.path.join(JOBSCRIPTS, "sweep.slurm"))


def main():
    prog = unittest.main(argv=[sys.argv[0], "-v"], exit=False)
    failed = {test.id() for test, _ in prog.result.failures + prog.result.errors}
    for test_id, path in JobscriptTest.directories.items():
        if test_id in failed:
            print(f"test_jobscripts: {test_id}: outputs kept in {path}", file=sys.stderr)
        else:
            shutil.rmtree(path, ignore_errors=True)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
