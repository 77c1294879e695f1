"""Deliberately broken copies of the project's C FMU LinearNomotoShip
(tests/thirdparty/linear_nomoto_ship), each with one fault, built with gcc in the tests:
the checker must report that fault and nothing else. LinearNomotoShip itself passes every
check (tests/fmicheck/test_check.py), so whatever a copy fails is its own fault.

Each variant is a list of (text in LinearNomotoShip.c, replacement); ``build(name, out)``
applies them (every text must be found exactly once), renames the modelIdentifier to
``Broken<Name>`` and compiles the FMU with tests/thirdparty/build.py.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from tests.thirdparty.build import HERE as THIRDPARTY
from tests.thirdparty.build import build_c_fmu

SOURCE = THIRDPARTY / "linear_nomoto_ship"

VARIANTS = {
    "Conformant": [],  # the control: LinearNomotoShip as it is, renamed
    # fmi2SetupExperiment answers fmi2OK in every state (and does nothing outside
    # instantiated): a call the state forbids, accepted (FMI 2.0 4.2.4)
    "AcceptsForbidden": [
        ('CHECK_STATE(c, "fmi2SetupExperiment", MASK_fmi2SetupExperiment);',
         "if (c == NULL) return fmi2Error;\n"
         "    if (c->s.mode != MODE_INSTANTIATED) return fmi2OK; /* BROKEN: forbidden call accepted */"),
    ],
    # integrates a fixed 0.1 s per fmi2DoStep whatever the communication step
    "StepDependent": [
        ("for (i = 0; i < n; i++) substep(s, h);",
         "(void)h; (void)i; substep(s, 0.1); /* BROKEN: 0.1 s of dynamics per call */"),
    ],
    # a segmentation fault in every fmi2DoStep that would advance time (a refused call is fine)
    "CrashesInDoStep": [
        ("#include <math.h>", "#include <math.h>\n#include <signal.h>"),
        ("if (communicationStepSize == 0.0) return fmi2OK;",
         "if (communicationStepSize == 0.0) return fmi2OK;\n"
         "    raise(SIGSEGV); /* BROKEN: as a wild pointer would */"),
    ],
    # the disturbance input lives in one static variable: shared by every instance and
    # untouched by fmi2Reset
    "LeaksState": [
        ("typedef struct { double psi, r, x, y; } Vec;",
         "static double shared_delta_dist; /* BROKEN: one for the whole process */\n\n"
         "typedef struct { double psi, r, x, y; } Vec;"),
        ("d.r = (s->K_gain * (delta + s->delta_dist) - v->r) / s->T_const;",
         "d.r = (s->K_gain * (delta + shared_delta_dist) - v->r) / s->T_const;"),
        ("case VR_DELTA_DIST: return &s->delta_dist;", "case VR_DELTA_DIST: return &shared_delta_dist;"),
    ],
}


# loops for ever in fmi2DoStep: checked with a short timeout only (tests/fmicheck/test_check.py)
HANGS = {
    "HangsInDoStep": [
        ("if (communicationStepSize == 0.0) return fmi2OK;",
         "if (communicationStepSize == 0.0) return fmi2OK;\n"
         "    for (volatile int spin = 1; spin;) {} /* BROKEN: never returns */"),
    ],
}


def build(name: str, out: Path) -> Path:
    """Compile the broken variant ``name`` into ``out``; -> the .fmu path."""
    ident = f"Broken{name}"
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / ident
        src.mkdir()
        code = (SOURCE / "LinearNomotoShip.c").read_text()
        for old, new in {**VARIANTS, **HANGS}[name]:
            if code.count(old) != 1:
                raise ValueError(f"{name}: {old!r} found {code.count(old)} times in LinearNomotoShip.c")
            code = code.replace(old, new)
        (src / f"{ident}.c").write_text(code)
        md = (SOURCE / "modelDescription.xml").read_text()
        md = md.replace('modelIdentifier="LinearNomotoShip"', f'modelIdentifier="{ident}"')
        md = md.replace('modelName="LinearNomotoShip"', f'modelName="{ident}"')
        (src / "modelDescription.xml").write_text(md)
        fmu = build_c_fmu(src, Path(out))
        shutil.rmtree(src, ignore_errors=True)
    return fmu
