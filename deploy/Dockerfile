# One image for router, learner and actors: the command picks the role.
#   docker build -f deploy/Dockerfile -t l2e .
FROM python:3.11-slim
WORKDIR /app
COPY pyproject.toml README.md ./
COPY l2e ./l2e
COPY deploy ./deploy
# torch is pinned to 2.13.0 in pyproject.toml; the CPU wheel index keeps the image small
RUN pip install --no-cache-dir --extra-index-url https://download.pytorch.org/whl/cpu .
ENTRYPOINT ["l2e"]
CMD ["--help"]
