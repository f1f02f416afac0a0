"""`psc schema`: the JSON Schema of problem files, generated from the types that parse them.

Every committed problem must pass it, and the bad inputs that break the structure (unknown
fields, wrong types, missing fields) must fail it. Numeric and physical rules are validation's
(`tests/bad_inputs/` checks those), so range violations may pass the schema.
"""

import json
import subprocess

import pytest

jsonschema = pytest.importorskip("jsonschema")


@pytest.fixture(scope="session")
def schema(root):
    binary = root / "target" / "release" / "psc"
    if not binary.exists():
        pytest.skip("target/release/psc is not built (cargo build --release)")
    out = subprocess.run([str(binary), "schema"], capture_output=True, text=True, check=True)
    s = json.loads(out.stdout)
    jsonschema.Draft202012Validator.check_schema(s)
    return jsonschema.Draft202012Validator(s)


def test_every_committed_problem_passes(schema, problems):
    files = sorted(problems.glob("*.json"))
    assert len(files) >= 30
    for f in files:
        errors = list(schema.iter_errors(json.loads(f.read_text())))
        assert not errors, f"{f.name}: {errors[0].message}"


STRUCTURAL = ("unknown field", "invalid type", "missing field", "unknown variant")


def test_structural_bad_inputs_fail(schema, root):
    cases = []
    for expect in sorted((root / "tests" / "bad_inputs").glob("*.expect")):
        text = expect.read_text()
        if any(k in text for k in STRUCTURAL):
            try:
                doc = json.loads(expect.with_suffix(".json").read_text())
            except ValueError:
                continue  # malformed JSON: no schema to apply
            cases.append((expect.stem, doc))
    assert len(cases) >= 10, [c[0] for c in cases]
    for name, doc in cases:
        assert list(schema.iter_errors(doc)), f"{name} passes the schema"


def test_hand_made_structural_errors_fail(schema, problems):
    good = json.loads((problems / "paper-table3.json").read_text())
    unknown = dict(good, colour="blue")
    wrong_type = json.loads(json.dumps(good))
    wrong_type["limits"]["distance"] = "far"
    missing = json.loads(json.dumps(good))
    del missing["limits"]["max_velocity"]
    bad_kind = json.loads(json.dumps(good))
    bad_kind["plant"]["kind"] = "crane"
    for doc in (unknown, wrong_type, missing, bad_kind):
        assert list(schema.iter_errors(doc))
    assert not list(schema.iter_errors(good))


def test_counts_are_integers_and_baselines_are_enumerated(schema, problems):
    good = json.loads((problems / "paper-table3.json").read_text())
    whole_float = json.loads(json.dumps(good))
    whole_float["plant"]["modes"] = 1.0  # JSON Schema's integer holds 1.0; psc reads it as 1
    assert not list(schema.iter_errors(whole_float))
    half = json.loads(json.dumps(good))
    half["plant"]["modes"] = 1.5
    assert list(schema.iter_errors(half))
    for names, ok in ((["zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei"], True), (["zw"], False)):
        doc = dict(good, baselines=names)
        assert (not list(schema.iter_errors(doc))) == ok, names
