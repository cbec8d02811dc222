"""Run a command as an unprivileged user, so that a permission error is really one.

Root reads and writes any folder whatever its mode, so a test run as root (CI, containers)
cannot see a permission error. As root, ``Nobody`` runs the command as uid/gid 65534 with
no groups (``setpriv``); as another user, as that user. It needs an interpreter that user
can execute, importing this checkout and the dependencies of the running one: the running
interpreter when it is readable by all, else a system Python of the same version given the
running environment's site-packages (the compiled packages share its ABI). ``Nobody.find``
says why when there is none, for the test's skip reason.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Nobody", "NOBODY", "ROOT"]

NOBODY = 65534
#: The checkout under test.
ROOT = Path(__file__).resolve().parents[2]
#: What a candidate interpreter must do as the user: import the checkout and its dependencies, as that user.
_CHECK = "import os, tinydsm.cli, numpy, matplotlib; assert os.geteuid() == {uid}, os.geteuid()"


@dataclass(frozen=True)
class Nobody:
    prefix: tuple[str, ...]  #: setpriv ... (empty when the tests do not run as root)
    python: str
    env: dict[str, str]
    home: Path  #: a folder the user owns: HOME, and where the test makes its folders

    @classmethod
    def find(cls) -> "Nobody | str":
        """The way to run as the unprivileged user, or why there is none."""
        root = os.geteuid() == 0
        prefix: tuple[str, ...] = ()
        if root:
            setpriv = shutil.which("setpriv")
            if setpriv is None:
                return "setpriv is not installed (util-linux)"
            prefix = (setpriv, f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups")
        home = Path(tempfile.mkdtemp(prefix="tinydsm-nobody-"))
        if root:
            os.chown(home, NOBODY, NOBODY)
        site = [p for p in dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]])]
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(home), "MPLCONFIGDIR": str(home),
               "LANG": "C.UTF-8", "PYTHONDONTWRITEBYTECODE": "1"}
        version = f"python{sys.version_info.major}.{sys.version_info.minor}"
        candidates = [(sys.executable, [str(ROOT)])]
        for other in (f"/usr/bin/{version}", f"/usr/local/bin/{version}", shutil.which(version)):
            if other and os.path.realpath(other) != os.path.realpath(sys.executable):
                candidates.append((other, [str(ROOT), *site]))
        for python, path in candidates:
            e = dict(env, PYTHONPATH=os.pathsep.join(path))
            check = _CHECK.format(uid=NOBODY if root else os.geteuid())
            r = subprocess.run([*prefix, python, "-c", check], env=e, cwd=home, capture_output=True, text=True)
            if r.returncode == 0:
                return cls(prefix, python, e, home)
        shutil.rmtree(home, ignore_errors=True)
        return f"no Python the unprivileged user can run imports tinydsm and its dependencies (tried {candidates})"

    def tinydsm(self, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
        """``python -m tinydsm ARGS`` as the user, in ``cwd`` (default: its home)."""
        return subprocess.run([*self.prefix, self.python, "-m", "tinydsm", *args], env=self.env,
                              cwd=cwd or self.home, capture_output=True, text=True, timeout=600)

    def folder(self, name: str, mode: int) -> Path:
        """A folder in the user's home, owned by the user, with ``mode``."""
        path = self.home / name
        path.mkdir()
        if self.prefix:
            os.chown(path, NOBODY, NOBODY)
        path.chmod(mode)
        return path

    def clean(self) -> None:
        os.chmod(self.home, 0o700)
        for d, dirs, _ in os.walk(self.home):  # give every folder its bits back before walking into it
            for x in dirs:
                os.chmod(os.path.join(d, x), 0o700)
        shutil.rmtree(self.home, ignore_errors=True)
