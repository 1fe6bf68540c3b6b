"""Command line: ``python -m estimator identify|filter``.

Errors in the input (missing column, NaNs, constant series, too few samples, bad options) print
one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from estimator.adaptive import FILTERS
from estimator.errors import DataError, DivergenceError, FitError, ModelError
from estimator.identify import ArimaModel, Identification, identify
from estimator.series import Series, block_average, load_series

__all__ = ["main"]

log = logging.getLogger(__name__)

#: Samples the ``filter`` command fits its model on when no ``--model`` is given.
FIT_SAMPLES = 10_000


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _order(text: str) -> tuple[int, int, int]:
    try:
        p, d, q = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"order must be p,d,q (three integers), got {text!r}") from None
    return p, d, q


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m estimator", description="Accelerometer error models and adaptive Kalman filters.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, help_text in (("identify", "identify an ARIMA model of a recorded series"),
                            ("filter", "filter a recorded series")):
        p = sub.add_parser(name, help=help_text)
        p.add_argument("data", type=Path, help="CSV or Parquet file")
        p.add_argument("--column", required=True, help="column holding the series")
        p.add_argument("--rate", type=float, required=True, help="sample rate in Hz")
        p.add_argument("--order", type=_order, help="fit this ARIMA order p,d,q instead of selecting one")
    ident = sub.choices["identify"]
    ident.add_argument("--average", type=float, metavar="SECONDS", help="average blocks of this length first")
    ident.add_argument("--criterion", choices=("bic", "aic"), default="bic")
    ident.add_argument("--max-p", type=int, default=4)
    ident.add_argument("--max-q", type=int, default=2)
    ident.add_argument("--measurement-noise", action="store_true", help="also fit a white measurement noise variance")
    ident.add_argument("--json", action="store_true", help="print one JSON object instead of the report")
    filt = sub.choices["filter"]
    filt.add_argument("--filter", choices=sorted(FILTERS), required=True)
    filt.add_argument("--b", type=float, default=0.97, help="forgetting factor (adaptive filters)")
    filt.add_argument("--model", type=Path, help="model JSON from 'identify --json' (default: fit one)")
    filt.add_argument("--r", type=float, help="initial measurement noise variance (default: from the model)")
    filt.add_argument("--fit-samples", type=int, default=FIT_SAMPLES,
                      help=f"samples to fit the model on when no --model is given (default {FIT_SAMPLES})")
    filt.add_argument("--truth", help="column with the true signal; prints the MSE")
    filt.add_argument("--out", type=Path, help="write the filtered series (CSV or .parquet)")
    return parser


def _report(ident: Identification) -> str:
    m, s = ident.model, ident.series
    lines = [f"series: {s.name} from {s.source}, {len(s)} samples at {s.rate:g} Hz"]
    for d, rep in enumerate(ident.stationarity):
        label = "raw" if d == 0 else f"difference {d}"
        lines.append(f"{label:>13}: runs test U = {rep.runs.u:.4f} (p = {rep.runs.pvalue:.3g}), "
                     f"ADF p = {rep.adf.pvalue:.3g}, KPSS p = {rep.kpss.pvalue:.3g} -> "
                     f"{'stationary' if rep.stationary else 'non-stationary'}")
    how = f"selected by {ident.criterion.upper()} among {len(ident.table)} fits" if ident.table else "given"
    lines.append(f"model: ARIMA{m.order} ({how}); AIC {m.aic:.2f}, BIC {m.bic:.2f}")
    for name, values, errors in (("ar", m.ar, m.bse["ar"]), ("ma", m.ma, m.bse["ma"])):
        for i, (v, e) in enumerate(zip(values, errors), 1):
            lines.append(f"  {name}.L{i:<2} {v: .6f} +- {e:.6f}")
    lines.append(f"  sigma2  {m.sigma2: .6g} +- {m.bse['sigma2']:.3g}")
    if m.order[1] == 0:
        lines.append(f"  mean    {m.mean: .6g}")
    if m.r:
        lines.append(f"  r       {m.r: .6g} +- {m.bse['r']:.3g}  (measurement noise variance)")
    lb = m.ljung_box
    lines.append(f"Ljung-Box Q({lb['lags']}) = {lb['statistic']:.3f}, p = {lb['pvalue']:.3g} "
                 f"({'residuals white' if lb['pvalue'] >= 0.05 else 'residual correlation left'})")
    return "\n".join(lines)


def _identify(args) -> int:
    series = load_series(args.data, args.column, args.rate)
    if args.average:
        series = block_average(series, args.average)
    ident = identify(series, order=args.order, criterion=args.criterion, max_p=args.max_p, max_q=args.max_q,
                     measurement_error=args.measurement_noise, progress=sys.stderr.isatty())
    print(json.dumps(ident.to_dict()) if args.json else _report(ident))
    return 0


def _filter_model(args, series: Series) -> ArimaModel:
    if args.model:
        try:
            return ArimaModel.from_dict(json.loads(args.model.read_text()))
        except (OSError, json.JSONDecodeError) as exc:
            raise ModelError(f"{args.model}: cannot read a model ({exc})") from None
    fit_on = Series(series.values[: args.fit_samples], series.rate, series.name, series.source)
    model = identify(fit_on, order=args.order, measurement_error=True).model
    print(f"model: ARIMA{model.order} fitted on {len(fit_on)} samples, sigma2 {model.sigma2:.4g}, r {model.r:.4g}")
    return model


def _filter(args) -> int:
    series = load_series(args.data, args.column, args.rate)
    model = _filter_model(args, series)
    r = args.r if args.r is not None else model.r
    if not r > 0:
        r = model.sigma2
        log.warning("measurement noise not identified from the data; starting from R = sigma2 = %g (see --r)", r)
    state_space = model.state_space(r=r)
    options = {} if args.filter == "kf" else {"b": args.b}
    filt = FILTERS[args.filter].from_model(state_space, **options)
    start = time.perf_counter()
    result = filt.filter(series.values, rate=series.rate)
    elapsed = time.perf_counter() - start
    print(f"{args.filter}: {len(result)} samples in {elapsed:.3f} s; final R {filt.R:.4g}, b {filt.b:.4g}")
    frame = result.to_pandas()
    frame.insert(0, "z", series.values)
    if args.truth:
        truth = load_series(args.data, args.truth, args.rate).values
        print(f"MSE against {args.truth}: filtered {result.mse(truth):.6g}, raw {np.mean((series.values - truth) ** 2):.6g}")
        frame.insert(1, args.truth, truth)
    if args.out:
        if args.out.suffix.lower() in (".parquet", ".pq"):
            frame.to_parquet(args.out)
        else:
            frame.to_csv(args.out)
        print(f"wrote {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(name)s: %(message)s")
    args = _parser().parse_args(argv)
    try:
        return _identify(args) if args.command == "identify" else _filter(args)
    except (DataError, ModelError, FitError, DivergenceError) as exc:
        print(f"python -m estimator {args.command}: error: {exc}", file=sys.stderr)
        return 2
