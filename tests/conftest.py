"""Suite-wide: the hypothesis profiles, the working-tree check, and a session cache of synthesised speech.

- ``tests/hypothesis_profiles.py`` registers the profiles (``default``, ``full``, ``nightly``) and loads the one
  ``HYPOTHESIS_PROFILE`` names, before any test module is imported.
- ``tests/worktree.py``: the session fails when the tests left a new or changed file in the checkout.
- ``speech`` (``tests/speech_cache.py``): espeak-ng's timeline and audio for a script, synthesised once per
  script text, voice and options (per process: each pytest-xdist worker has its own).  It is for tests
  whose subject is what is done with speech; tests of the synthesis itself (determinism, workers,
  timeouts, faults) call the engine.
- ``tests/run_time.py``: the last line of a parallel run gives its wall time, the CPU it used, the host's
  speed (the benchmark's calibration loop) and the wall time scaled to the reference host's speed.
- ``legacy_decoders`` (``tests/fba/legacy_hook.py``): every FBA stream the encoder writes is checked for the
  segment ends where reference-derived decoders stop (issue 18); the test that wrote one fails.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator

import pytest

from tests import (
    hypothesis_profiles,  # noqa: F401  (registers and loads the profiles)
    run_time,  # here, not in pytest_configure: its clock starts when it is imported
)
from tests.fba import legacy_hook
from tests.speech_cache import SpeechCache
from tests.worktree import pytest_sessionfinish, pytest_sessionstart, pytest_terminal_summary

__all__ = [
    "SLOW_FIRST",
    "legacy_decoders",
    "pytest_collection_modifyitems",
    "pytest_configure",
    "pytest_sessionfinish",
    "pytest_sessionstart",
    "pytest_terminal_summary",
    "speech",
]


@pytest.fixture(scope="session", autouse=True)
def legacy_decoders() -> Iterator[None]:
    """Every stream the FBA encoder writes in this process is checked (see ``tests/fba/legacy_hook.py``)."""
    uninstall = legacy_hook.install()
    yield
    uninstall()


@pytest.fixture(scope="session")
def speech(tmp_path_factory: pytest.TempPathFactory) -> SpeechCache:
    """Synthesised speech shared by the tests of one process (see :class:`SpeechCache`)."""
    return SpeechCache(tmp_path_factory.mktemp("speech"))


# The longest tests (about 1.5 s and more when the suite has the cores to itself), longest first: run first,
# so that under pytest-xdist no worker starts one of them while the others run out of work.  Only the order
# changes; a name missing here (a new slow test) only makes the end of a parallel run more uneven.  Tests in
# an xdist_group are dispatched before all others anyway (--dist loadgroup sends the largest units first).
# The order is that of the longest of two parallel runs' durations of each (other work shared the two cores
# then, so each test took about twice as long as alone).
SLOW_FIRST = (
    "tests/vtts/test_receiver.py::test_memory_stays_flat_over_a_ten_times_longer_stream",
    "tests/conformance/test_external_decoder.py::test_mpeg4fa_behind_a_wrapper_passes_the_suites",
    "tests/vtts/test_receiver.py::test_streamed_equals_batch_on_every_vtts_vector",
    "tests/fba/test_legacy.py::test_the_other_flush_decodes_exactly_within_its_slack",
    "tests/robustness/test_vectors.py::test_vector_decodes_and_every_truncation_is_clean",
    "tests/robustness/test_frame_budget.py::test_the_reproducers_through_the_command_line",
    "tests/robustness/test_hostile_text.py::test_animation_memory_does_not_grow_with_frames",
    "tests/render/test_html_player.py::test_chromium_draws_the_python_frames",
    "tests/conformance/test_suites.py::test_every_suite_passes",
    "tests/converter/test_curves.py::test_target_is_reached_exactly_at_t0_plus_t_and_held",
    "tests/robustness/test_readers.py::test_boundary_values_in_every_length_field",
    "tests/fba/test_fast_paths.py::test_repeat_cache_through_halvings_matches_the_plain_model",
    "tests/fba/test_core.py::test_long_p_runs_with_model_halving_and_errors_late_in_a_run",
    "tests/robustness/test_crafted_fuzz.py::test_crafted_mode_finds_planted_defects_and_nothing_on_a_fixed_reader",
    "tests/converter/test_issue17_face.py::test_brake_only_where_the_paper_curve_leaves_the_bounds",
    "tests/conformance/test_external_decoder.py::test_a_failing_silent_or_hanging_decoder_is_an_error",
    "tests/robustness/test_cli_options.py::test_good_values_still_pass",
    "tests/conformance/test_external_decoder.py::test_a_wrong_value_fails_with_the_first_difference",
    "tests/test_new_user.py::test_plot_writes_the_format_its_extension_names",
    "tests/fba/test_core.py::test_random_tables_code_the_same",
    "tests/table/test_fuzz.py::test_fap_like_noise",
    "tests/systems/test_mp4.py::test_mangled_files_raise_only_input_errors",
    "tests/robustness/test_crafted_fuzz.py::test_command_line_crafted_mode",
    "tests/robustness/test_hostile_readers.py::test_every_header_damage_is_an_input_error",
    "tests/vtts/test_vtts.py::test_encoder_is_deterministic_across_processes",
    "tests/conformance/test_suites.py::test_vectors_with_a_carried_timeline_decode_bit_exactly_with_the_speech_engine_off",
    "tests/fba/test_fast_paths.py::test_decoder_fast_path_reads_what_the_reference_reads",
    "tests/robustness/test_readers.py::test_truncation_at_every_byte",
    "tests/conformance/test_external_decoder.py::test_mpeg4fa_behind_a_wrapper_rejects_the_negative_suite",
    "tests/converter/test_issue17_face.py::test_limited_segments_stay_within_start_target_and_margin",
    "tests/robustness/test_hostile_containers.py::test_the_box_count_is_capped",
    "tests/fba/test_fast_paths.py::test_encoder_fast_path_writes_the_reference_bytes",
    "tests/vtts/test_vtts.py::test_pauses_and_long_sentences_travel_end_to_end",
    "tests/fba/test_fast_paths.py::test_every_truncation_and_bit_flip_of_one_stream",
    "tests/robustness/test_fuzzer.py::test_a_short_run_over_every_reader_finds_nothing",
    "tests/robustness/test_hostile_containers.py::test_user_data_is_capped",
    "tests/robustness/test_cli.py::test_ctrl_c_at_any_moment_leaves_nothing_partial",
    "tests/robustness/test_hostile_text.py::test_prepared_under_a_cpu_limit",
    "tests/fba/test_legacy.py::test_random_tables",
    "tests/robustness/test_resource_limits.py::test_crafted_input_ends_within_the_limits",
    "tests/fba/test_core.py::test_models_agree_through_halving",
    "tests/test_worktree.py::test_a_session_that_writes_into_the_checkout_fails_and_names_the_paths",
    "tests/fba/test_chunked.py::test_joined_chunks_decode_to_the_closed_loop",
    "tests/robustness/test_hostile_text.py::test_sigterm_while_speaking",
    "tests/converter/test_cli.py::test_plot_writes_a_png",
    "tests/fba/test_core.py::test_conformance_vectors_decode_and_encode_the_same",
    "tests/systems/test_mp4.py::test_reading_is_linear_in_the_number_of_samples",
    "tests/converter/test_convert.py::test_streaming_equals_batch",
    "tests/render/test_html_player.py::test_page_is_ready_without_errors",
    "tests/fba/test_roundtrip.py::test_round_trip",
    "tests/table/test_fuzz.py::test_json_shaped_noise",
    "tests/robustness/test_hostile_containers.py::test_vtts_resync_any_damaged_fap_byte",
    "tests/fba/test_cli_fba.py::test_subprocess_smoke",
    "tests/systems/test_flexmux.py::test_truncation_of_three_streams_at_every_byte_is_an_input_error",
    "tests/fba/test_arith.py::test_against_exact_fraction_coder",
    "tests/systems/test_flexmux.py::test_mangled_streams_raise_only_input_errors",
    "tests/fba/test_fast_paths.py::test_splitting_by_the_encoders_plane_offsets_equals_splitting_by_decoding",
    "tests/fba/test_core.py::test_segments_code_the_same",
    "tests/vtts/test_vtts.py::test_carriage_splits_and_joins_exactly_and_both_containers_round_trip",
    "tests/speech/test_speech_cli.py::test_two_fresh_processes_give_identical_bytes",
    "tests/fba/test_bad_input.py::test_damaged_streams_only_raise_input_errors",
    "tests/robustness/test_frame_budget.py::test_a_streamed_fap_stream_pays_for_its_frames_as_it_goes",
    "tests/fba/test_roundtrip.py::test_hold_is_the_default",
    "tests/conformance/test_external_decoder.py::test_non_canonical_text_fails_and_says_so",
    "tests/fba/test_core.py::test_damaged_streams_fail_the_same",
    "tests/fba/test_core.py::test_arbitrary_bits_decode_the_same",
    "tests/robustness/test_hostile_text.py::test_sigterm_while_writing_removes_the_temporary_file",
    "tests/fba/test_models.py::test_updates_and_halving_agree",
    "tests/test_worktree.py::test_a_clean_session_passes_and_the_variable_switches_the_check_off",
    "tests/fba/test_fast_paths.py::test_decoder_fast_path_fails_like_the_reference",
    "tests/vtts/test_receiver.py::test_frames_come_out_before_the_input_ends_through_a_pipe",
    "tests/robustness/test_fuzzer.py::test_command_line_from_a_fresh_checkout",
    "tests/conformance/test_external_decoder.py::test_a_decoder_that_accepts_damaged_streams_fails_the_negative_suite",
    "tests/fba/test_legacy.py::test_the_all_intra_stream",
    "tests/test_imports.py::test_the_graph_is_read",
    "tests/robustness/test_hostile_text.py::test_what_sigkill_leaves_the_next_run_removes",
    "tests/script/test_incremental.py::test_chunked_reading_gives_the_batch_sentences",
    "tests/robustness/test_hostile_text.py::test_silence_is_written_piece_by_piece",
    "tests/robustness/test_hostile_text.py::test_a_ttsi_text_of_errors_gives_a_short_report",
    "tests/systems/test_mp4.py::test_hypothesis_round_trip",
    "tests/robustness/test_hostile_containers.py::test_the_box_cap_holds_inside_udta",
    "tests/systems/test_flexmux_streaming.py::test_any_hand_over_order_gives_the_batch_bytes",
    "tests/render/test_pictures.py::test_gif_is_deterministic_and_timed",
    "tests/test_version.py::test_cli_package_and_metadata_agree",
    "tests/robustness/test_cli.py::test_ctrl_c_while_the_output_is_written",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: k for k, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("[", 1)[0], len(rank)))


def pytest_collection_finish(session: pytest.Session) -> None:
    """What the process holds once the tests are collected (numpy, hypothesis, mpeg4fa, the test modules)
    lives to the end: frozen, the cyclic collector's full passes skip it.  They took 5 % of the robustness
    and core tests' CPU, half of it spent walking those objects again and again (gc.callbacks, measured)."""
    gc.collect()
    gc.freeze()


def pytest_configure(config: pytest.Config) -> None:
    """The summary lines of skips for missing system tools (tests/system_tools.py) and of the run's time
    (tests/run_time.py), in the controller only."""
    from tests import system_tools

    if not hasattr(config, "workerinput"):
        config.pluginmanager.register(system_tools, "mpeg4fa-system-tools")
        config.pluginmanager.register(run_time, "mpeg4fa-run-time")
