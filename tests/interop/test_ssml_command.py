"""``mpeg4fa ssml SCRIPT --for polly|azure``, run as a user runs it (the real CLI, a process of its own: tests/cli_run.py)."""

from __future__ import annotations

import subprocess
from pathlib import Path

from tests.cli_run import run_mpeg4fa_text

SCRIPT = "Tom \\< Jerry & co. <PAUSE 500> <FAP 3 100 200>Bye.\n"


def _ssml(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "s.txt").write_text(SCRIPT, encoding="utf-8")
    return run_mpeg4fa_text("ssml", *args, cwd=tmp_path)


def test_polly_on_stdout(tmp_path: Path) -> None:
    run = _ssml(tmp_path, "s.txt", "--for", "polly")
    assert (run.returncode, run.stderr) == (0, "")
    assert run.stdout == '<speak>Tom &lt; Jerry &amp; co. <break time="500ms"/> <mark name="b0"/>Bye.</speak>\n'


def test_azure_into_a_file_with_voice_and_language(tmp_path: Path) -> None:
    run = _ssml(
        tmp_path, "s.txt", "--for", "azure", "--voice", "en-GB-SoniaNeural", "--language", "en-GB", "-o", "a.xml"
    )
    assert (run.returncode, run.stdout, run.stderr) == (0, "", "")
    assert (tmp_path / "a.xml").read_text(encoding="utf-8") == (
        '<speak version="1.0" xmlns="http://www.w3.org/2001/10/synthesis" xml:lang="en-GB">'
        '<voice name="en-GB-SoniaNeural">Tom &lt; Jerry &amp; co. <break time="500ms"/> '
        '<bookmark mark="b0"/>Bye.</voice></speak>\n'
    )


def test_a_bad_script_is_exit_1_with_its_place(tmp_path: Path) -> None:
    (tmp_path / "bad.txt").write_text("Hi <FAP 99 1 1> x\n", encoding="utf-8")
    run = _ssml(tmp_path, "bad.txt", "--for", "polly", "-o", "out.ssml")
    assert run.returncode == 1
    assert run.stderr.startswith("mpeg4fa: bad.txt:1:9: ") and "Traceback" not in run.stderr
    assert not (tmp_path / "out.ssml").exists()


def test_usage_errors_are_exit_2(tmp_path: Path) -> None:
    for args in (["s.txt"], ["s.txt", "--for", "google"], ["s.txt", "--for", "azure", "--language", 'en"x']):
        run = _ssml(tmp_path, *args, "-o", "out.ssml")
        assert run.returncode == 2, (args, run.stderr)
        assert "Traceback" not in run.stderr and run.stderr.strip().splitlines()[-1].startswith("mpeg4fa ssml: error:")
        assert not (tmp_path / "out.ssml").exists()


def test_voice_and_language_are_escaped_as_xml_attributes() -> None:
    """The library takes any voice and language (the CLI refuses quotes): an XML parser gives them back."""
    import xml.etree.ElementTree as ET

    from mpeg4fa.interop.ssml import script_ssml
    from mpeg4fa.script import parse_script

    voice, language = 'Sonia "Neural" & <co>\tx\ny', "en-GB'"
    root = ET.fromstring(script_ssml(parse_script("Hello.\n"), "azure", voice=voice, language=language))
    assert root.get("{http://www.w3.org/XML/1998/namespace}lang") == language
    assert root[0].get("name") == voice
