"""docs/persistence.md's costs of the snapshot store ("Costs" and "Why a minimal store"), as
bench/bench_persist.py measures them now: the store's geometry, its code, RAM and cycles on the
Cortex-M0+, an hour's wear over seeds 1-3, the interrupts-off windows and the pose link's bytes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.bench_module import load_bench
from tinydsm.config.robot import load_robot
from tinydsm.model.persist import robot_geometry

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "persistence.md"
BENCH = load_bench("bench_persist")


def costs() -> dict[str, str]:
    """The Costs table: what -> figure."""
    section = DOC.read_text().split("\n## Costs", 1)[1].split("\n**", 1)[0]
    return {r[0].strip(): r[1].strip() for r in (ln.strip("|").split("|") for ln in section.splitlines()
                                                  if ln.startswith("| ") and not ln.startswith("| what"))}


def numbers(text: str) -> list[float]:
    return [float(v.replace(",", "")) for v in re.findall(r"\d[\d,]*(?:\.\d+)?", text)]


def test_the_store_link_and_interrupt_figures_are_the_geometry_s():
    store, table = BENCH.store_costs(load_robot()), costs()
    assert numbers(table["snapshot"]) == [store["record_bytes"], 24, store["image_bytes"], store["slot_bytes"]]
    sectors = store["store_flash_bytes"] // 4096
    assert numbers(table["store"]) == [store["store_flash_bytes"], sectors, store["slots"]]
    geo = robot_geometry(load_robot(), store["image_bytes"])
    erase = BENCH.ERASE_MS * geo.group_bytes // 4096  # the bench's windows (its wear() has them too)
    assert numbers(table["interrupts off"]) == [erase, BENCH.PROGRAM_MS, round(erase + BENCH.PROGRAM_MS * geo.pages, 1),
                                                round(BENCH.PROGRAM_MS * geo.pages, 1)]
    link = BENCH.link(load_robot(), erase)
    text = " ".join(DOC.read_text().split())
    assert (f"At {link['baud']:,} baud a {link['frame_bytes']}-byte frame (COBS between zero bytes) takes "
            f"{link['frame_ms']:.2f} ms, and the UART's {link['fifo_bytes']}-byte RX FIFO holds one frame "
            f"({link['fifo_ms']:.2f} ms). During an erase's {erase:.0f} ms up to "
            f"{link['bytes_arriving_in_erase_window']} bytes can arrive") in text


def test_the_code_ram_and_cycles_are_the_target_s(target_build):
    store, table = BENCH.store_costs(load_robot()), costs()
    assert numbers(table["code on the M0+"]) == [store["code_bytes"]]
    assert numbers(table["RAM"]) == [store["ram_static_bytes"], store["ram_stack_bytes"]]
    save, boot, *times = numbers(table["a save, a boot"])
    assert (save, boot) == (store["save_cycles"], store["boot_cycles"])
    assert times == [round(store["save_cycles"] / 125e6 * 1e3, 1), round(store["boot_cycles"] / 125e6 * 1e3, 1), 125]
    text = " ".join(DOC.read_text().split())
    assert (f"- {store['code_bytes']:,} bytes of code; - {store['ram_static_bytes']} bytes of static RAM and "
            f"{store['ram_stack_bytes']} bytes of stack at most;") in text


@pytest.mark.slow
def test_an_hours_wear_is_the_bench_s():
    """Three 60-minute developments without a cut (some 3 s)."""
    wear, table = BENCH.wear(load_robot(), [1, 2, 3]), costs()
    hours = wear["per_hour"]
    span = lambda key, scale=1: [round(min(h[key] for h in hours) / scale), round(max(h[key] for h in hours) / scale)]  # noqa: E731
    assert numbers(table["per development hour"]) == [*span("snapshots"), *span("bytes_programmed", 1000),
                                                      *span("sectors_erased"), 1, 3]
    worst, years = numbers(table["endurance"])[0], numbers(table["endurance"])[1]
    assert worst == max(h["max_erases_one_sector"] for h in hours)
    assert years == round(wear["years_to_endurance"], 1)
    assert numbers(table["interrupts off"]) == [round(v, 1) for v in wear["interrupts_off_ms"].values()]


@pytest.mark.slow
def test_the_power_cut_table_of_docs_results_md_is_the_bench_s():
    """docs/results.md, "Power cuts": seeds 1-10, 20 cuts each, uninterrupted and cut (some 8 s)."""
    from tests.results_doc import section_text, tables

    pc = BENCH.power_cuts(load_robot(), list(range(1, 11)), 20)
    heading = "## Power cuts (`tinydsm run --power-cuts 20`, docs/persistence.md)"
    (rows,) = tables(heading, "\n## ")
    assert rows == [[str(r["seed"]), f"{r['cuts']} ({r['writes']})", str(r["steps_lost"]), f"{r['with_cuts_min']:.2f} min",
                     f"{r['uninterrupted_min']:.2f} min", f"{r['overtime_min']:.2f} min"] for r in pc["runs"]]
    text = section_text(heading, "\n## ")
    assert f"Development completes on {pc['completed']} of {pc['seeds']} seeds" in text
    assert (f"The delay against the uninterrupted run is {pc['delay_min_median']:.2f} min (median) and "
            f"{pc['delay_min_mean']:.2f} min (mean)") in text
    late = [r for r in pc["runs"] if r["with_cuts_min"] > 15]
    assert len(late) == 1 and f"Seed {late[0]['seed']} is the only one that needed time past its 15 minutes to learn " \
        f"all five skills ({late[0]['with_cuts_min'] - 15:.2f} min past them)" in text
    # why each run went past its 15 minutes: only in the step under way, for its cuts, or to learn again
    def words(values: list) -> str:
        return ", ".join(values[:-1]) + f" and {values[-1]}"

    step = [r for r in pc["runs"] if r["overtime_only_last_step"]]
    seeds, last_cuts = words([str(r["seed"]) for r in step]), words([f"{r['last_cut_min']:.2f}" for r in step])
    assert (f"Seeds {seeds} made their last cut at {last_cuts} min and had E = 5 at their 15 minutes: they went "
            f"past them only in the step under way at them") in text
    cutting = [r for r in pc["runs"] if r["last_cut_min"] > 15]
    assert (f"Seeds {words([str(r['seed']) for r in cutting])} went past their 15 minutes to make their cuts, the last "
            f"at {min(r['last_cut_min'] for r in cutting):.2f} to {max(r['last_cut_min'] for r in cutting):.2f} min") in text
    (relearn,) = [r for r in pc["runs"] if r not in step and r not in cutting]
    assert relearn["with_cuts_min"] < 15 and relearn["e_at_minutes"] < 5 and (
        f"Seed {relearn['seed']} made its last cut at {relearn['last_cut_min']:.2f} min and went past its 15 minutes "
        f"to learn again a skill it had lost (E = {relearn['e_at_minutes']} at them)") in text


def test_the_store_s_sizing_is_the_wear_goal_s():
    """"Sizing the store": the erases an hour the goal allows, the sectors the design rate needs,
    and what three sectors would carry, from the params' one definition of each."""
    from tinydsm.model.params import DESIGN_SNAPSHOTS_PER_HOUR, ERASE_CYCLES, PERSIST_SECTORS, WEAR_GOAL_YEARS

    text = " ".join(DOC.read_text().split())
    hours = WEAR_GOAL_YEARS * 365  # one development hour a day
    allowed = ERASE_CYCLES / hours
    per_sector = robot_geometry(load_robot(), BENCH.store_costs(load_robot())["image_bytes"]).per_group
    needs = DESIGN_SNAPSHOTS_PER_HOUR / (per_sector * allowed)
    assert (f"The goal is {WEAR_GOAL_YEARS} years (`WEAR_GOAL_YEARS`) to the W25Q16JV's {ERASE_CYCLES:,} erase cycles "
            f"at one development hour a day: at most {ERASE_CYCLES:,} / {hours:,} = {allowed:.1f} erases of one "
            f"sector an hour. The store is sized for {DESIGN_SNAPSHOTS_PER_HOUR} snapshots an hour") in text
    words = {3: "three", 4: "four"}
    assert (f"With {words[per_sector]} snapshots to a sector, S sectors see {DESIGN_SNAPSHOTS_PER_HOUR} / "
            f"({per_sector} S) erases of each an hour, so S >= {needs:.2f}: the default is {PERSIST_SECTORS} "
            "sectors") in text and PERSIST_SECTORS == int(needs) + 1
    assert f"three would carry {allowed * per_sector * 3:.0f} snapshots an hour" in text


@pytest.mark.slow
def test_the_store_s_sizing_is_the_bench_s():
    """docs/persistence.md, "Sizing the store": the wear goal's erases an hour, the sectors the
    design rate needs, two sectors' measured years and three's rate (some 10 s: the hour's
    developments of seeds 1-3 in stores of 2 and 3 sectors); docs/results.md quotes the 2 too."""
    size = BENCH.sizing(load_robot(), [1, 2, 3])
    two, three = size["sizes"][2], size["sizes"][3]
    assert two["years_to_endurance"] < BENCH.WEAR_GOAL_YEARS <= three["years_to_endurance"]
    text = " ".join(DOC.read_text().split())
    assert (f"at most 100,000 / 3,650 = {size['allowed_erases_per_hour']:.1f} erases of one sector an hour"
            in text)
    assert f"so S >= {size['sectors_needed']:.2f}: the default is 4 sectors" in text
    assert (f"Two sectors measured {two['years_to_endurance']:.1f} years, short of the goal; "
            f"three would carry {three['snapshots_per_hour_within_goal']:.0f} snapshots an hour (seeds 1-3") in text
    results = " ".join((ROOT / "docs" / "results.md").read_text().split())
    assert f"(seeds 1-3; 2 sectors gave {two['years_to_endurance']:.1f})" in results


def test_the_1000_skill_build_s_store_is_the_one_its_snapshot_needs():
    """"The 1,000-skill build's 103 KB snapshot takes 26 sectors a slot; that build sets a
    52-sector store": its geometry, as the SDK build test (test_generate_sdk._store_for) sets it."""
    from tinydsm.model.agent import memory_map
    from tinydsm.model.persist import SECTOR, geometry, min_sectors
    from tinydsm.plan.scale import with_copies

    robot = with_copies(load_robot(), "ML", 995)
    image = len(memory_map(robot).sram)
    sectors = min_sectors(image)
    g = geometry(0, sectors * SECTOR, image)
    assert g.groups == 2 and sectors > robot.persist.sectors
    assert (f"The {len(robot.skills):,}-skill build's {g.record_bytes / 1000:.0f} KB snapshot takes "
            f"{g.group_bytes // SECTOR} sectors a slot; that build sets a {sectors}-sector store, because the default "
            f"{robot.persist.sectors} sectors cannot hold two such slots") in " ".join(DOC.read_text().split())


def test_the_power_cut_run_s_gaps_and_overtime_are_its_own():
    from tinydsm.experiments.power_cuts import MAX_GAP, OVERTIME_MINUTES

    text = " ".join(DOC.read_text().split())
    assert f"each cut comes after a gap of 1 to {MAX_GAP} writes" in text
    assert f"at most {OVERTIME_MINUTES:g} minutes more (`OVERTIME_MINUTES`)" in text
