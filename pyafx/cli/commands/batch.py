"""``pyafx batch render|convert|validate|dibr-make GLOB -o DIR``: many files as Dask tasks
(:func:`pyafx.batch.run`), on a LocalCluster or ``--scheduler tcp://host:8786``."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import allow_outside_option, time_option
from pyafx.cli.commands.render import render_kwargs, render_options

__all__ = ["register", "cluster_options"]


def cluster_options(f):
    """Where a batch job runs: ``--scheduler``, ``--workers``, ``--retries`` (shared with
    ``pyafx animate --frames-on-cluster``)."""
    opts = [
        click.option("--scheduler", default=None, metavar="ADDRESS", envvar="DASK_SCHEDULER_ADDRESS",
                     help="A running Dask scheduler, e.g. tcp://host:8786 (default: "
                          "$DASK_SCHEDULER_ADDRESS, else a local cluster of one process per core)."),
        click.option("--workers", default=None, type=click.IntRange(1),
                     help="Worker processes of the local cluster [one per core]."),
        click.option("--retries", default=2, show_default=True, type=click.IntRange(0),
                     help="Times a task is re-run when its worker dies."),
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def _job_options(f):
    opts = [
        click.argument("patterns", nargs=-1, required=True, metavar="GLOB..."),
        click.option("--resume/--no-resume", default=True, show_default=True,
                     help="Skip inputs the journal records as done with the same input and options."),
        click.option("--chunk", default=None, type=click.IntRange(1),
                     help="Inputs per Dask task [about a quarter of each worker's share, at most 32]."),
        cluster_options,
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def _output_option(required: bool):
    return click.option("-o", "--output", "out_dir", required=required, type=click.Path(file_okay=False),
                        help="Output folder (inputs keep their paths below the glob's base folder); "
                             "the journal pyafx-batch.jsonl goes there"
                             + ("" if required else " [the current folder]") + ".")


def _finish(result) -> None:
    c = result.counts
    click.echo(f"{c.get('ok', 0)} ok, {c.get('failed', 0)} failed, {c.get('skipped', 0)} skipped "
               f"(already done); journal {result.journal}")
    if not result.ok:
        raise SystemExit(1)


def register(main: click.Group) -> None:
    """Add the ``batch`` command group to ``main``."""
    from pyafx.batch import run

    @main.group()
    def batch() -> None:
        """Run a command over many files as Dask tasks (pip install 'pyafx[batch]').

        Each input gets one line in OUT/pyafx-batch.jsonl: input, output, status, warnings,
        error, seconds. A re-run skips what is done; a failing input is recorded and the
        job goes on; the exit status is 1 when any input failed.
        """

    @batch.command("render")
    @_job_options
    @_output_option(True)
    @time_option()
    @render_options
    def render(patterns, out_dir, resume, chunk, scheduler, workers, retries, time_s, **kw):
        """Render every scene GLOB matches to OUT/<path>.png."""
        opts = render_kwargs(**kw)
        allow = opts.pop("allow_outside")
        if click.get_current_context().get_parameter_source("max_memory").name == "DEFAULT":
            opts["max_memory"] = None           # each worker's own default: half its memory
        opts["time_s"] = time_s
        _finish(run("render", patterns, out_dir, options=opts, allow_outside=allow, scheduler=scheduler,
                    workers=workers, retries=retries, resume=resume, chunk=chunk, progress=True))

    @batch.command("convert")
    @_job_options
    @_output_option(True)
    @click.option("--to", "to", required=True, help="Output format: bt xmt wrl x3dv x3d gltf glb ply.")
    @click.option("--lossy", is_flag=True, help="MPEG-4 outputs: drop what has no MPEG-4 form, with a warning.")
    @click.option("--copy-media", is_flag=True, help="Copy the files relative URLs name beside each output.")
    @allow_outside_option
    def convert(patterns, out_dir, resume, chunk, scheduler, workers, retries, to, lossy, copy_media, allow_outside):
        """Convert every scene GLOB matches to OUT/<path>.<ext of --to>."""
        _finish(run("convert", patterns, out_dir, to=to, options={"lossy": lossy, "copy_media": copy_media},
                    allow_outside=allow_outside, scheduler=scheduler, workers=workers, retries=retries,
                    resume=resume, chunk=chunk, progress=True))

    @batch.command("validate")
    @_job_options
    @_output_option(False)
    @click.option("--max-memory", default=None, metavar="SIZE", help="Memory budget per task, e.g. 4G.")
    @allow_outside_option
    def validate(patterns, out_dir, resume, chunk, scheduler, workers, retries, max_memory, allow_outside):
        """Validate every scene GLOB matches; problems go to the journal."""
        _finish(run("validate", patterns, out_dir, options={"max_memory": max_memory},
                    allow_outside=allow_outside, scheduler=scheduler, workers=workers, retries=retries,
                    resume=resume, chunk=chunk, progress=True))

    @batch.command("dibr-make")
    @_job_options
    @_output_option(True)
    @click.option("--layout", default=None, help="box, orbit:N, point, point:1, point:x|y|z (as dibr make).")
    @click.option("--resolution", default=None, type=click.IntRange(4, 8192))
    @click.option("--depth-bits", default=16, show_default=True, type=click.IntRange(2, 32))
    @click.option("--maps", default="color,depth,normal", show_default=True)
    @click.option("--layers", default=None, type=click.IntRange(1, 1024))
    @click.option("--lighting", type=click.Choice(["lit", "unlit"]), default=None)
    @time_option(0.0, "Scene time in seconds (animated sources).")
    @allow_outside_option
    def dibr_make(patterns, out_dir, resume, chunk, scheduler, workers, retries, layout, resolution, depth_bits,
                  maps, layers, lighting, time_s, allow_outside):
        """Make a DIBR object (OUT/<path>.bt and its images) of every source GLOB matches."""
        opts = dict(layout=layout, resolution=resolution, depth_bits=depth_bits, layers=layers,
                    maps=tuple(m.strip() for m in maps.split(",") if m.strip()), lighting=lighting,
                    time_s=time_s)
        _finish(run("dibr-make", patterns, out_dir, options=opts, allow_outside=allow_outside,
                    scheduler=scheduler, workers=workers, retries=retries, resume=resume, chunk=chunk, progress=True))
