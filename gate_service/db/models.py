"""SQLAlchemy 2 models. The store turns these into wire objects; routes never see them."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    Boolean,
    DateTime,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    false,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column


class Base(DeclarativeBase):
    pass


class ExperimentRow(Base):
    __tablename__ = "experiments"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(128), unique=True)
    spec: Mapped[str] = mapped_column(Text)
    spec_hash: Mapped[str] = mapped_column(String(80))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    # the protocol that made the rows (schemas.experiments.ExperimentProtocol as JSON)
    protocol: Mapped[str | None] = mapped_column(Text, nullable=True)
    protocol_hash: Mapped[str | None] = mapped_column(String(80), nullable=True)


class EntityRow(Base):
    __tablename__ = "entities"
    __table_args__ = (UniqueConstraint("kind", "name", name="uq_entities_kind_name"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(128))
    name: Mapped[str] = mapped_column(String(128))
    attributes: Mapped[str] = mapped_column(Text)
    version: Mapped[int] = mapped_column(Integer)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class EntityRefRow(Base):
    """Which entities an experiment's stored results name (for the 409-unless-forced rule)."""

    __tablename__ = "entity_refs"
    # the key is all the table holds: one B-tree on SQLite, not rows plus an index (0006)
    __table_args__ = {"sqlite_with_rowid": False}

    experiment_id: Mapped[int] = mapped_column(
        ForeignKey("experiments.id", ondelete="CASCADE"), primary_key=True
    )
    kind: Mapped[str] = mapped_column(String(128), primary_key=True)
    name: Mapped[str] = mapped_column(String(256), primary_key=True)


class IngestBatchRow(Base):
    """One accepted POST of results, per distinct producer in it: the provenance of its rows."""

    __tablename__ = "ingest_batches"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    experiment_id: Mapped[int] = mapped_column(ForeignKey("experiments.id", ondelete="CASCADE"))
    request_id: Mapped[str] = mapped_column(String(36), index=True)
    producer_name: Mapped[str | None] = mapped_column(String(128))
    producer_version: Mapped[str | None] = mapped_column(String(64))
    run_id: Mapped[str | None] = mapped_column(String(128))
    n_rows: Mapped[int] = mapped_column(Integer)
    inserted: Mapped[int] = mapped_column(Integer)
    duplicates: Mapped[int] = mapped_column(Integer)
    received_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class ResultRecord(Base):
    __tablename__ = "results"
    __table_args__ = (
        UniqueConstraint("experiment_id", "unit_key", "replicate", name="uq_results_key"),
        Index("ix_results_batch", "batch_id"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    experiment_id: Mapped[int] = mapped_column(ForeignKey("experiments.id", ondelete="CASCADE"))
    #: canonical JSON list of the unit key values, in the experiment's unit_keys order
    unit_key: Mapped[str] = mapped_column(Text)
    #: tagged text: '' (none), 'i:<int>' or 's:<str>'
    replicate: Mapped[str] = mapped_column(String(260))
    measures: Mapped[str] = mapped_column(Text)
    covariates: Mapped[str] = mapped_column(Text)
    batch_id: Mapped[int] = mapped_column(ForeignKey("ingest_batches.id"))


class ApiTokenRow(Base):
    __tablename__ = "api_tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    role: Mapped[str] = mapped_column(String(16))
    name: Mapped[str] = mapped_column(String(128))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    revoked_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    last_used_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    #: a revoked token an admin released (`tokens.release_open_mode`): it no longer keeps
    #: the store out of open mode
    open_mode_released: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())


class ClaimRow(Base):
    """One immutable version of a claim spec."""

    __tablename__ = "claims"
    __table_args__ = (UniqueConstraint("name", "version", name="uq_claims_name_version"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(128), index=True)
    version: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(32))
    experiment: Mapped[str] = mapped_column(String(128), index=True)
    spec: Mapped[str] = mapped_column(Text)
    spec_hash: Mapped[str] = mapped_column(String(80))
    preregistered: Mapped[bool] = mapped_column(Boolean)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class ClaimRefusalRow(Base):
    """The latest refused post of a claim name: what was posted and why it was refused
    (a refused claim stores no claim version, so its page shows this instead)."""

    __tablename__ = "claim_refusals"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(128), unique=True)
    experiment: Mapped[str] = mapped_column(String(128))
    spec: Mapped[str] = mapped_column(Text)
    reason: Mapped[str] = mapped_column(Text)
    refused_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class VerdictRow(Base):
    """One evaluation of a claim version; ``data_state`` tells whether it went stale."""

    __tablename__ = "verdicts"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    claim_id: Mapped[int] = mapped_column(ForeignKey("claims.id", ondelete="CASCADE"), index=True)
    body: Mapped[str] = mapped_column(Text)
    data_hash: Mapped[str] = mapped_column(String(80))
    #: rows stored for the experiment and the versions of the entities it names, at evaluation
    data_state: Mapped[str] = mapped_column(Text)
    evaluated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
