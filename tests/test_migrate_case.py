#!/usr/bin/python3
"""tools/migrate_case.py on small cases of the layout before grainflow 0.2: a case it can
migrate (its output parses and holds the moved keys), and cases it must refuse with exit
code 2, the key's JSON pointer and nothing written (issue 36, item 5)."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "migrate_case.py")

OLD_CASE = {
    "domain": {"min_m": [0, 0, 0], "max_m": [0.1, 0.005, 0.25]},
    "bed": {"min_m": [0, 0, 0], "counts": [8, 1, 4], "spacing_m": 0.0025},
    "boundary": {"model": "mirror_walls", "parameters": {
        "faces": {"y_min": "free", "y_max": "free", "z_max": "open"},
        "plates": [{"name": "gate", "min_m": [0, 0, 0.1], "max_m": [0.1, 0.005, 0.1], "removable": True}]}},
}


def migrate(text, *options):
    """Runs the tool on a case file holding `text`: (exit code, stdout, stderr, the file after)."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "old.json")
        with open(path, "w") as f:
            f.write(text)
        result = subprocess.run([sys.executable, TOOL, path, *options], capture_output=True, text=True)
        with open(path) as f:
            return result.returncode, result.stdout, result.stderr, f.read()


def with_change(pointer, value):
    """OLD_CASE as text with the value at `pointer` (a /-separated path) set to `value` (JSON text)."""
    case = json.loads(json.dumps(OLD_CASE))
    keys = pointer.split("/")[1:]
    parent = case
    for key in keys[:-1]:
        parent = parent[int(key)] if isinstance(parent, list) else parent[key]
    parent[int(keys[-1]) if isinstance(parent, list) else keys[-1]] = "@@"
    return json.dumps(case).replace('"@@"', value)


class MigrateCase(unittest.TestCase):
    def test_a_case_it_migrates(self):
        code, out, err, _ = migrate(json.dumps(OLD_CASE))
        self.assertEqual(code, 0, err)
        new = json.loads(out)
        self.assertEqual(new["geometry"]["domain"], OLD_CASE["domain"])
        self.assertEqual(new["geometry"]["faces"], {"y_min": "symmetry", "y_max": "symmetry", "z_max": "open"})
        self.assertEqual(new["geometry"]["patches"][0]["name"], "gate")
        self.assertNotIn("parameters", new["boundary"])

    def assert_refused(self, text, words, *options):
        code, out, err, after = migrate(text, *options)
        self.assertEqual(code, 2, err)
        self.assertEqual(out, "")
        self.assertEqual(after, text)  # --in-place too leaves the file as it was
        self.assertNotIn("Traceback", err)
        for word in words:
            self.assertIn(word, err)

    def test_a_number_beyond_a_double_is_refused_not_written_as_infinity(self):
        for number in ("1e400", "-1e999", "Infinity", "NaN"):
            with self.subTest(number=number):
                self.assert_refused(with_change("/bed/spacing_m", number),
                                    ["old.json: /bed/spacing_m: expected a number within a double's range", number])
        self.assert_refused(with_change("/domain/max_m/2", "1e400"), ["/domain/max_m/2:", "1e400"], "--in-place")

    def test_an_unknown_face_type_is_refused_with_its_path(self):
        self.assert_refused(with_change("/boundary/parameters/faces/z_max", '"slippery"'),
                            ["/boundary/parameters/faces/z_max: expected one of \"solid\"", 'a string "slippery"'])
        self.assert_refused(with_change("/boundary/parameters/faces", '{"top": "solid"}'),
                            ["/boundary/parameters/faces/top: expected one of \"x_min\""])

    def test_a_section_of_the_wrong_type_is_refused_with_its_path(self):
        self.assert_refused(with_change("/boundary/parameters/plates", '{"name": "gate"}'),
                            ["/boundary/parameters/plates: expected an array, found an object"])
        self.assert_refused(with_change("/boundary/parameters/plates/0", "3"),
                            ["/boundary/parameters/plates/0: expected an object, found a number 3"])
        self.assert_refused("[1, 2]", ["old.json: /: expected an object, found an array"])

    def test_a_file_it_cannot_read(self):
        self.assert_refused("{\"domain\": ", ["old.json:1:12: expected valid JSON"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
